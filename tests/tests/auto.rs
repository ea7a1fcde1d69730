//! The configuration chooser (`slicemask::config`): deterministic and total on every kind
//! of scene, never starving an axis, and the index it configures answers as brute force.

use proptest::prelude::*;
use slicemask::config::{
    bucket_width, choose, choose_among, domain_of, width_bucket, Config, SceneSummary, Workload,
    POSITION_BUCKETS,
};
use slicemask::{Aabb, IdOrder, Layout, Options};
use slicemask_std::auto::choose_for;
use slicemask_std::synthetic::{clustered_boxes, uniform_boxes, SplitMix64};
use slicemask_std::GrowableMasks;
use slicemask_tests::box_in_unit;

const WORKLOADS: [Workload; 4] = [
    Workload::BOXES,
    Workload::CELLS,
    Workload::PAIRS,
    Workload::RAYS,
];

/// Builds `config` over `boxes` and checks box queries (exact), a sample of cells and
/// the pair count against brute force over the grid's own cover ranges.
fn answers_as_brute_force<const D: usize>(config: &Config<D>, boxes: &[Aabb<D>]) {
    let grid = config.grid().expect("a valid grid");
    let mut index = GrowableMasks::from_config(config, boxes.len()).expect("an index");
    index.build(boxes).expect("every box inside the domain");
    index.validate().expect("consistent");
    let covers: Vec<_> = boxes.iter().map(|b| grid.cover(b).unwrap()).collect();
    for (i, q) in boxes.iter().enumerate().step_by(boxes.len() / 20 + 1) {
        let mut got: Vec<u32> = index.overlapping(q).unwrap().exact(boxes).iter().collect();
        got.sort_unstable();
        let want: Vec<u32> = (0..boxes.len() as u32)
            .filter(|&j| boxes[j as usize].intersects(q))
            .collect();
        assert_eq!(got, want, "box query around object {i}, {config}");
        let cell = covers[i].lo;
        let mut got: Vec<u32> = index.cell(cell).unwrap().iter().collect();
        got.sort_unstable();
        let want: Vec<u32> = (0..boxes.len() as u32)
            .filter(|&j| covers[j as usize].contains(cell))
            .collect();
        assert_eq!(got, want, "cell {cell:?}, {config}");
    }
    if boxes.len() <= 3000 {
        let mut want = 0;
        for a in 0..covers.len() {
            for b in a + 1..covers.len() {
                want += usize::from(covers[a].overlaps(&covers[b]));
            }
        }
        assert_eq!(index.pairs().count(), want, "pairs, {config}");
    }
}

fn check_config<const D: usize>(config: &Config<D>) {
    let grid = config.grid().expect("the chosen grid is valid");
    for (&m, &s) in config.slices.iter().zip(grid.slices().iter()) {
        assert!(m >= 1 && m == s);
    }
    assert!(config.estimated_ns.is_finite() && config.estimated_ns >= 0.0);
}

#[test]
fn empty_scene_gives_a_valid_configuration() {
    let summary = SceneSummary::<3>::from_boxes(&[]);
    assert_eq!(summary.count, 0);
    for w in WORKLOADS {
        let c = choose(&summary, &w);
        check_config(&c);
        assert_eq!(c.slices, [1, 1, 1]);
        assert!(!c.options.summaries && !c.options.curve_ids);
        let index = GrowableMasks::from_config(&c, 0).unwrap();
        assert!(index.is_empty());
    }
}

#[test]
fn one_box_and_identical_boxes() {
    let one = [Aabb::new([1.0, 2.0, 3.0], [1.5, 2.5, 3.5])];
    for w in WORKLOADS {
        let c = choose_for(&one, &w);
        check_config(&c);
        answers_as_brute_force(&c, &one);
    }
    let same = vec![Aabb::new([1.0, 2.0, 3.0], [1.5, 2.5, 3.5]); 500];
    for w in WORKLOADS {
        let c = choose_for(&same, &w);
        check_config(&c);
        answers_as_brute_force(&c, &same);
    }
    // Identical points: no extent on any axis.
    let points = vec![Aabb::new([7.0; 3], [7.0; 3]); 100];
    let c = choose_for(&points, &Workload::BOXES);
    check_config(&c);
    assert_eq!(c.slices, [1, 1, 1], "no extent, nothing to slice");
    answers_as_brute_force(&c, &points);
}

#[test]
fn zero_width_axis_gets_one_slice_and_the_others_are_sliced() {
    // A 2-D scene in 3-D: every box has z = 5 exactly.
    let mut boxes = uniform_boxes::<3>(5000, 0.01, 3);
    for b in &mut boxes {
        b.lo[2] = 5.0;
        b.hi[2] = 5.0;
    }
    let c = choose_for(&boxes, &Workload::BOXES);
    check_config(&c);
    assert_eq!(c.slices[2], 1);
    assert!(c.slices[0] >= 8 && c.slices[1] >= 8, "{c}");
    let d = domain_of(&SceneSummary::from_boxes(&boxes));
    assert!(
        d.lo[2] < 5.0 && d.hi[2] > 5.0,
        "the flat axis is widened: {d:?}"
    );
    answers_as_brute_force(&c, &boxes);
}

#[test]
fn degenerate_extents_are_total() {
    let tiny = 1e-30f32;
    let scenes: Vec<Vec<Aabb<3>>> = vec![
        // Subnormal extents.
        vec![
            Aabb::new([0.0; 3], [tiny; 3]),
            Aabb::new([tiny; 3], [2.0 * tiny; 3]),
        ],
        // Huge coordinates, near f32::MAX.
        vec![
            Aabb::new([f32::MAX / 2.0; 3], [f32::MAX; 3]),
            Aabb::new([-f32::MAX; 3], [-f32::MAX / 2.0; 3]),
        ],
        // A single huge point.
        vec![Aabb::new([f32::MAX; 3], [f32::MAX; 3])],
        vec![Aabb::new([-f32::MAX; 3], [-f32::MAX; 3])],
        // Mixed: one axis enormous, one tiny, one zero.
        vec![
            Aabb::new([-1e30, 0.0, 1.0], [1e30, 1e-20, 1.0]),
            Aabb::new([0.0, 0.5e-20, 1.0], [1.0, 1e-20, 1.0]),
        ],
    ];
    for boxes in scenes {
        for w in WORKLOADS {
            let c = choose_for(&boxes, &w);
            check_config(&c);
            answers_as_brute_force(&c, &boxes);
        }
    }
}

#[test]
fn invalid_boxes_are_counted_not_summarised() {
    let boxes = [
        Aabb::new([f32::NAN, 0.0], [1.0, 1.0]),
        Aabb::new([2.0, 0.0], [1.0, 1.0]), // inverted
        Aabb::new([0.0, f32::INFINITY], [1.0, 1.0]),
        Aabb::new([0.0, 0.0], [1.0, 1.0]),
    ];
    let s = SceneSummary::from_boxes(&boxes);
    assert_eq!((s.count, s.rejected), (1, 3));
    assert_eq!(s.bounds, Some(Aabb::new([0.0, 0.0], [1.0, 1.0])));
    check_config(&choose(&s, &Workload::BOXES));
}

#[test]
fn ten_million_box_summary() {
    // A synthetic summary: 10^7 boxes of width ~1e-3 spread evenly over the unit cube.
    let mut s = SceneSummary::<3>::empty();
    s.count = 10_000_000;
    s.bounds = Some(Aabb::new([0.0; 3], [1.0; 3]));
    for axis in 0..3 {
        s.widths[axis][width_bucket(1e-3)] = 10_000_000;
        s.positions[axis] = [(10_000_000 / POSITION_BUCKETS) as u32; POSITION_BUCKETS];
    }
    for w in WORKLOADS {
        let c = choose(&s, &w);
        check_config(&c);
        assert_eq!(c.objects, 10_000_000);
        assert!(c.options.summaries && c.options.curve_ids, "{w:?}: {c}");
        if w == Workload::PAIRS {
            // Not the sweep: its run of partner words per object grows with the count, so
            // past a few 10^5 uniform boxes one region query per object in curve order
            // wins (the auto bench at 10^6: 0.47 s a pass against 1.0-1.3 s swept).
            assert_eq!(c.options.id_order, IdOrder::Hilbert, "{w:?}: {c}");
        }
        // Stored boxes serve the exact test of box queries only.
        assert_eq!(c.options.stored_boxes, w == Workload::BOXES, "{w:?}: {c}");
        assert!(c.slices.iter().all(|&m| m >= 16), "{w:?}: {c}");
    }
    // Within a memory budget of 64 MB it still answers, and fits.
    let budget = Workload {
        memory_budget: Some(64 << 20),
        ..Workload::BOXES
    };
    let c = choose(&s, &budget);
    check_config(&c);
    assert!(c.estimated_bytes <= 64 << 20, "{c}");
    // The grid of the chosen configuration is valid and an index builds (empty, with a
    // small capacity: the configuration, not 10^7 boxes, is under test).
    let mut index = GrowableMasks::from_config(&c, 64).unwrap();
    index
        .insert(&Aabb::new([0.5; 3], [0.501; 3]))
        .expect("an insert");
    index.validate().unwrap();
}

#[test]
fn deterministic() {
    let boxes = clustered_boxes::<3>(20_000, 12, 0.004, 9);
    for w in WORKLOADS {
        let a = choose_for(&boxes, &w);
        let b = choose_for(&boxes, &w);
        assert_eq!(a, b);
        assert_eq!(format!("{a:?}"), format!("{b:?}"));
    }
}

#[test]
fn display_names_the_id_order() {
    let boxes = uniform_boxes::<3>(16_384, 0.02, 3);
    let pairs = choose_for(&boxes, &Workload::PAIRS).to_string();
    assert!(pairs.contains("curve ids on (sweep order)"), "{pairs}");
    let queries = choose_for(&boxes, &Workload::BOXES).to_string();
    assert!(
        queries.contains("curve ids on (Hilbert order)"),
        "{queries}"
    );
}

#[test]
fn debug_and_display_show_what_to_pin() {
    let boxes = uniform_boxes::<3>(10_000, 0.02, 1);
    let c = choose_for(&boxes, &Workload::BOXES);
    let debug = format!("{c:?}");
    for needle in [
        "slices",
        "options",
        "layout",
        "summaries",
        "curve_ids",
        "domain",
    ] {
        assert!(debug.contains(needle), "{debug}");
    }
    let shown = c.to_string();
    assert!(shown.contains(&format!("{:?}", c.slices)), "{shown}");
    assert!(shown.contains("layout"), "{shown}");
}

#[test]
fn width_histogram_is_within_half_an_octave() {
    for w in [1e-6f32, 0.003, 0.5, 1.0, 7.0, 1234.5] {
        let back = bucket_width(width_bucket(w));
        assert!(back > w / 1.5 && back < w * 1.5, "{w} -> {back}");
    }
    assert_eq!(bucket_width(width_bucket(0.0)), 0.0);
}

/// Slice width on `axis` of the chosen grid.
fn slice_width<const D: usize>(c: &Config<D>, axis: usize) -> f32 {
    (c.domain.hi[axis] - c.domain.lo[axis]) / c.slices[axis] as f32
}

#[test]
fn flat_scene_does_not_starve_the_thin_axis() {
    // 20,000 small boxes in a slab 100 × 100 × 1: the thin axis is still sliced about
    // as finely as the objects are small, not 1 slice for its aspect of 1/100.
    let mut rng = SplitMix64::new(5);
    let boxes: Vec<Aabb<3>> = (0..20_000)
        .map(|_| {
            let lo = [
                100.0 * rng.next_f32(),
                100.0 * rng.next_f32(),
                rng.next_f32(),
            ];
            Aabb::new(lo, [lo[0] + 0.05, lo[1] + 0.05, lo[2] + 0.05])
        })
        .collect();
    let c = choose_for(&boxes, &Workload::BOXES);
    assert!(c.slices[2] >= 3, "thin axis starved: {c}");
    assert!(c.slices[0] >= 16 && c.slices[1] >= 16, "{c}");
    answers_as_brute_force(&c, &boxes);
}

#[test]
fn long_scene_slices_the_long_axis_most() {
    // 20,000 boxes along a 1000 × 1 × 1 rod.
    let mut rng = SplitMix64::new(6);
    let boxes: Vec<Aabb<3>> = (0..20_000)
        .map(|_| {
            let lo = [1000.0 * rng.next_f32(), rng.next_f32(), rng.next_f32()];
            Aabb::new(lo, [lo[0] + 0.02, lo[1] + 0.02, lo[2] + 0.02])
        })
        .collect();
    let c = choose_for(&boxes, &Workload::BOXES);
    assert!(c.slices[0] > 4 * c.slices[1].max(c.slices[2]), "{c}");
    assert!(
        c.slices[1] >= 2 && c.slices[2] >= 2,
        "short axes starved: {c}"
    );
    answers_as_brute_force(&c, &boxes);
}

#[test]
fn floor_polygon_does_not_starve_an_axis() {
    // Small objects standing on a floor that spans the whole scene in x and y: the floor
    // is one box of full width; the median width ignores it.
    let mut boxes = uniform_boxes::<3>(10_000, 0.01, 8);
    boxes.push(Aabb::new([0.0, 0.0, 0.0], [1.02, 1.02, 0.0]));
    let with_floor = choose_for(&boxes, &Workload::BOXES);
    let without = choose_for(&boxes[..10_000], &Workload::BOXES);
    for axis in 0..3 {
        let (a, b) = (with_floor.slices[axis], without.slices[axis]);
        assert!(
            a * 2 >= b && b * 2 >= a,
            "axis {axis}: {a} with the floor, {b} without"
        );
    }
    assert!(with_floor.slices.iter().all(|&m| m >= 8), "{with_floor}");
    answers_as_brute_force(&with_floor, &boxes);
}

#[test]
fn clustered_scene_is_sliced_finer_than_its_extent_suggests() {
    // The same boxes packed into a few clumps: the local density is higher, so slices are
    // at least as fine as for the same number spread evenly.
    let clustered = clustered_boxes::<3>(20_000, 5, 0.003, 4);
    let spread = uniform_boxes::<3>(20_000, 0.003, 4);
    let c = choose_for(&clustered, &Workload::BOXES);
    let u = choose_for(&spread, &Workload::BOXES);
    let s = SceneSummary::from_boxes(&clustered);
    assert!((0..3).all(|a| s.spread(a) < 0.7), "clumps are detected");
    for axis in 0..3 {
        assert!(
            slice_width(&c, axis) <= slice_width(&u, axis) * 1.01,
            "axis {axis}: clustered {c}, uniform {u}"
        );
    }
    answers_as_brute_force(&c, &clustered);
}

#[test]
fn large_scenes_get_summaries_and_curve_ids_small_ones_stay_plain() {
    let small = uniform_boxes::<3>(50, 0.1, 2);
    let c = choose_for(&small, &Workload::BOXES);
    assert!(!c.options.summaries && !c.options.curve_ids, "{c}");
    let large = uniform_boxes::<3>(100_000, 0.005, 2);
    let c = choose_for(&large, &Workload::BOXES);
    assert!(c.options.summaries && c.options.curve_ids, "{c}");
}

#[test]
fn small_scene_does_not_buy_slices_for_nothing() {
    // 64 boxes, about one per slice at M = 7: without the thrift step the model's nearly
    // flat curve bought 224×192×192 prefix/suffix slices (10 KB for one mask word of
    // objects, and moves 10× dearer) for a nanosecond of modelled query time.
    let boxes = uniform_boxes::<3>(64, 0.16, 11);
    let c = choose_for(&boxes, &Workload::BOXES);
    assert!(c.slices.iter().all(|&m| m <= 96), "{c}");
    assert!(c.estimated_bytes <= 5 << 10, "{c}");
    // The step stops at 32 slices an axis: rays, best at a few slices, are left alone.
    let rays = choose_for(&boxes, &Workload::RAYS);
    assert!(rays.slices.iter().all(|&m| m < 32), "{rays}");
}

#[test]
fn small_pair_pass_is_priced_as_the_bit_parallel_sweep() {
    // One to four mask words: the pair pass sweeps every slice of every axis, so its cost
    // grows with M; priced as one query per object it looked M-free and got 27-33 slices
    // an axis for 64 boxes, where the small bench measured 7-16 fastest.
    for (p, side) in [(64, 0.16), (256, 0.1)] {
        let boxes = uniform_boxes::<3>(p, side, 11);
        let c = choose_for(&boxes, &Workload::PAIRS);
        assert!(c.slices.iter().all(|&m| m <= 24), "{p}: {c}");
        assert_eq!(c.options.layout, Layout::Slices, "{p}: {c}");
    }
}

#[test]
fn rays_and_moves_keep_the_slices_layout_cheap() {
    // Many moves: prefix/suffix masks pay O(M) bits per move, so the chooser avoids them.
    let boxes = uniform_boxes::<3>(20_000, 0.01, 2);
    let moves = Workload {
        moves: 100.0,
        ..Workload::BOXES
    };
    assert_eq!(choose_for(&boxes, &moves).options.layout, Layout::Slices);
}

#[test]
fn curve_id_inserts_reuse_freed_ids_and_stay_consistent() {
    let boxes = uniform_boxes::<3>(3000, 0.01, 12);
    let c = choose_for(&boxes, &Workload::BOXES);
    let mut index = GrowableMasks::from_config(&c, 1).unwrap();
    // Inserted one by one (growing), then removed and inserted again.
    for (i, b) in boxes.iter().enumerate() {
        assert_eq!(index.insert(b).unwrap(), i as u32, "fresh ids in order");
    }
    index.validate().unwrap();
    for id in (0..3000).step_by(7) {
        index.remove(id).unwrap();
    }
    index.validate().unwrap();
    let mut reused: Vec<u32> = (0..3000)
        .step_by(7)
        .map(|i| index.insert(&boxes[i as usize]).unwrap())
        .collect();
    reused.sort_unstable();
    assert_eq!(reused, (0..3000).step_by(7).collect::<Vec<u32>>());
    index.validate().unwrap();
    index.reorder(&boxes).unwrap();
    index.remove(5).unwrap();
    index.remove(2999).unwrap();
    let mut again = vec![
        index.insert(&boxes[5]).unwrap(),
        index.insert(&boxes[2999]).unwrap(),
    ];
    again.sort_unstable();
    assert_eq!(again, [5, 2999]);
    index.validate().unwrap();
    assert_eq!(index.len(), 3000);
}

#[test]
fn reorder_pays_only_with_curve_ids_and_enough_queries() {
    let boxes = uniform_boxes::<3>(100_000, 0.005, 2);
    let c = choose_for(&boxes, &Workload::BOXES);
    assert!(c.options.curve_ids);
    assert!(!c.reorder_pays(0, 1_000_000));
    assert!(!c.reorder_pays(10, 10));
    assert!(c.reorder_pays(50_000, 10_000_000_000), "{c}");
    let plain = Config {
        options: slicemask::Options::PLAIN,
        ..c
    };
    assert!(!plain.reorder_pays(50_000, 100_000_000));
}

#[test]
fn few_uniform_boxes_are_seen_as_spread() {
    // 64 random centres in 64 position buckets leave about a third of the buckets empty by
    // chance alone; that is no clustering (it used to read as half the extent filled, and
    // the chooser gave 64 boxes one slice for rays: 2.4× slower than 4 per axis).
    for seed in 0..8 {
        let boxes = uniform_boxes::<3>(64, 0.05, seed);
        let s = SceneSummary::from_boxes(&boxes);
        for axis in 0..3 {
            assert!(
                s.spread(axis) > 0.7,
                "seed {seed} axis {axis}: {}",
                s.spread(axis)
            );
        }
        let rays = choose_for(&boxes, &Workload::RAYS);
        assert!(rays.slices.iter().all(|&m| m > 1), "seed {seed}: {rays}");
    }
    // Every box in one bucket is still one bucket's worth.
    let same = vec![Aabb::new([0.5; 3], [0.51; 3]); 100];
    let mut with_corners = same.clone();
    with_corners.push(Aabb::new([0.0; 3], [0.01; 3]));
    with_corners.push(Aabb::new([0.99; 3], [1.0; 3]));
    let s = SceneSummary::from_boxes(&with_corners);
    for axis in 0..3 {
        assert!(s.spread(axis) < 0.05, "axis {axis}: {}", s.spread(axis));
    }
}

#[test]
fn choose_among_keeps_to_the_options_given() {
    let boxes = uniform_boxes::<3>(20_000, 0.01, 5);
    let s = SceneSummary::from_boxes(&boxes);
    for w in WORKLOADS {
        for options in [
            Options::PLAIN,
            Options::PLAIN.with_layout(Layout::PrefixSuffix),
            Options::PLAIN.with_id_order(IdOrder::Sweep),
        ] {
            // One option, even one the chooser would not offer for this workload, is priced.
            let c = choose_among(&s, &w, &[options]);
            assert_eq!(c.options, options, "{w:?}");
            check_config(&c);
        }
        assert_eq!(choose_among(&s, &w, &[]).options, Options::PLAIN);
    }
}

#[test]
fn sweep_order_only_for_pairs() {
    let boxes = uniform_boxes::<3>(16_384, 0.02, 3);
    for w in [Workload::BOXES, Workload::CELLS, Workload::RAYS] {
        let c = choose_for(&boxes, &w);
        assert!(
            !(c.options.curve_ids && c.options.id_order == IdOrder::Sweep),
            "{w:?}: {c}"
        );
    }
    // The pair pass: sweep order (measured 1.7× faster than curve ids with summaries on
    // 16,384 uniform boxes in the auto bench).
    let c = choose_for(&boxes, &Workload::PAIRS);
    assert!(
        c.options.curve_ids && c.options.id_order == IdOrder::Sweep,
        "{c}"
    );
    let small = uniform_boxes::<3>(2_000, 0.03, 3);
    let c = choose_for(&small, &Workload::PAIRS);
    answers_as_brute_force(&c, &small);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn chosen_index_answers_as_brute_force(
        boxes in proptest::collection::vec(box_in_unit::<3>(16), 1..300),
        w in 0usize..4,
    ) {
        let c = choose_for(&boxes, &WORKLOADS[w]);
        check_config(&c);
        answers_as_brute_force(&c, &boxes);
    }

    #[test]
    fn chosen_index_answers_as_brute_force_2d_clumps(
        n in 1usize..2000,
        clumps in 1usize..6,
        seed in 0u64..1000,
    ) {
        let boxes = clustered_boxes::<2>(n, clumps, 0.01, seed);
        let c = choose_for(&boxes, &Workload::BOXES);
        check_config(&c);
        answers_as_brute_force(&c, &boxes);
    }
}

/// The chooser keeps the boxes in the index for box queries on large scenes only, counts
/// them in the configuration's bytes, and leaves them out when a budget the caller gave
/// has no room for them.
#[test]
fn stored_boxes_for_large_box_query_scenes_within_the_budget() {
    let summary = |n: u64| {
        let mut s = SceneSummary::<3>::empty();
        s.count = n;
        s.bounds = Some(Aabb::new([0.0; 3], [1.0; 3]));
        for axis in 0..3 {
            s.widths[axis][width_bucket(0.5 / (n as f32).cbrt())] = n as u32;
            s.positions[axis] = [(n / POSITION_BUCKETS as u64) as u32; POSITION_BUCKETS];
        }
        s
    };
    let small = choose(&summary(20_000), &Workload::BOXES);
    assert!(!small.options.stored_boxes, "{small}");
    let large = choose(&summary(300_000), &Workload::BOXES);
    assert!(large.options.stored_boxes, "{large}");
    let without = slicemask::config::bytes_of(
        300_000.0,
        &large.slices,
        &large.options.with_stored_boxes(false),
    );
    // 2·3 floats for each of the 64·W slots.
    let words = 300_000u64.div_ceil(64);
    assert_eq!(large.estimated_bytes - without, 24 * 64 * words, "{large}");
    // A budget with no room for them: the same kind of index, without boxes, that fits.
    let tight = Workload {
        memory_budget: Some(without),
        ..Workload::BOXES
    };
    let c = choose(&summary(300_000), &tight);
    assert!(
        !c.options.stored_boxes && c.estimated_bytes <= without,
        "{c}"
    );
    // An index of the configuration keeps them.
    let index = GrowableMasks::from_config(&large, 64).unwrap();
    assert!(index.keeps_boxes());
}
