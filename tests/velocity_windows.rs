//! The windows of the velocity precision table: each holds the first k returns and nothing of
//! the later ones (from the kernels' supports), and overlapping returns are refused.

use tprf::inverse::velocity::window_bins;
use tprf::inverse::InverseError;
use tprf::scalar::ratio;
use tprf::sensor::Envelope;

#[test]
fn windows_end_at_the_first_bin_edge_after_a_returns_kernel() {
    // A box pulse of width 1 (support [0, 1]) stretched by 1/D: a return at t = 2 with
    // D = 1/2 covers [2, 4]; one at t = 5 with D = 1/4 covers [5, 9]. With bins of 1/2 from
    // 0 the first return's window ends at the edge 4: 8 bins; return 2 starts at 5 ≥ 4.
    let pulse: Envelope = "box:1".parse().unwrap();
    let returns = vec![(2.0, ratio(1, 2)), (5.0, ratio(1, 4))];
    let d = Envelope::Dirac;
    assert_eq!(
        window_bins(&returns, 1, &pulse, &d, 0.0, 0.5, None).unwrap(),
        8
    );
    // No third return: the window for two returns ends after the second's kernel, at 9
    // (18 bins), or at the last bin; with fewer returns than asked, every bin.
    assert_eq!(
        window_bins(&returns, 2, &pulse, &d, 0.0, 0.5, Some(40)).unwrap(),
        18
    );
    assert_eq!(
        window_bins(&returns, 2, &pulse, &d, 0.0, 0.5, Some(10)).unwrap(),
        10
    );
    assert_eq!(
        window_bins(&returns, 3, &pulse, &d, 0.0, 0.5, Some(40)).unwrap(),
        40
    );
    // Bins of 3/4: 4 is not an edge; the window runs to 6 · 3/4 = 9/2 (6 bins), still
    // before 5.
    assert_eq!(
        window_bins(&returns, 1, &pulse, &d, 0.0, 0.75, None).unwrap(),
        6
    );
    // A second return at 4.25 starts after the kernel (4) but inside the last bin [15/4, 9/2):
    // no window separates them.
    let close = vec![(2.0, ratio(1, 2)), (4.25, ratio(1, 4))];
    assert_eq!(
        window_bins(&close, 1, &pulse, &d, 0.0, 0.5, None).unwrap(),
        8
    );
    let err = window_bins(&close, 1, &pulse, &d, 0.0, 0.75, None).unwrap_err();
    match err {
        InverseError::OverlappingReturns {
            first,
            next,
            end,
            start,
            ..
        } => assert_eq!((first, next, end, start), (1, 2, 4.5, 4.25)),
        e => panic!("{e}"),
    }
    // Overlap proper: a second return at 3.5 while the first lasts until 4.
    let overlapping = vec![(2.0, ratio(1, 2)), (3.5, ratio(1, 2))];
    let err = window_bins(&overlapping, 1, &pulse, &d, 0.0, 0.5, None).unwrap_err();
    assert!(err.to_string().contains("returns 1 and 2 overlap"), "{err}");
    // The detector response widens the support: box:1 ∗ box:1/2 reaches 1/D + 1/2 = 5/2
    // after t = 2, i.e. 9/2: 9 bins of 1/2.
    let response: Envelope = "box:1/2".parse().unwrap();
    assert_eq!(
        window_bins(&returns, 1, &pulse, &response, 0.0, 0.5, None).unwrap(),
        9
    );
}
