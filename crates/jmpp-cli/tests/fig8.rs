//! Fig. 8's class-aware prediction over seeds 1–5 at r = 1 and 0.8, in a test binary of its
//! own (r = 0.5 and 0.2 are in `fig8_low_rates.rs`): the longest statistical check of the
//! suite, run beside the others.

mod common;

#[test]
fn fig8_class_aware_coverage_over_seeds_1_to_5_at_high_rates() {
    common::check_fig8_class_aware("1,0.8");
}
