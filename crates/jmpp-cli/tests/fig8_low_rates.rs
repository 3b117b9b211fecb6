//! Fig. 8's class-aware prediction over seeds 1–5 at r = 0.5 and 0.2, in a test binary of its
//! own (r = 1 and 0.8 are in `fig8.rs`).

mod common;

#[test]
fn fig8_class_aware_coverage_over_seeds_1_to_5_at_low_rates() {
    common::check_fig8_class_aware("0.5,0.2");
}
