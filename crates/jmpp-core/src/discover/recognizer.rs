//! The one interface of Step 4's online recognizers: fed the population after each segment
//! round, a recognizer re-clusters it, keeps class identities from round to round and logs
//! births and deaths ([`ClassEvent`]). Two implementations:
//!
//! * [`Recognizer`]: re-clustering of point profiles with a cluster-count criterion (BIC, or
//!   the paper's penalised within-cluster variance), the paper's Step 4 as written;
//! * [`MixtureRecognizer`]: the class-prior mixture over each object's grid likelihood, with
//!   births by a likelihood-ratio test (Fig. 11's default).
//!
//! Not recognizers: the novelty test ([`crate::discover::novelty_test`]) is a test statistic
//! that needs every class's true prior (Fig. 11's ceiling), and batch discovery
//! ([`crate::discover::batch`]) is one clustering of recorded tracks, which a later run extends
//! by starting from its saved classes.

use crate::discover::class_mixture::{MixtureRecognizer, Population};
use crate::discover::recognition::{ClassEvent, Recognizer};
use crate::model::mobility::MotionProfile;

/// A Step 4 recognizer.
pub trait ClassRecognizer {
    /// What it reads of the population each round.
    type Input<'a>;

    /// One round over the whole population (every object seen so far, in a fixed order):
    /// re-cluster, then each object's class id (ids are stable across rounds and never reused).
    fn round(&mut self, input: Self::Input<'_>) -> Vec<usize>;

    /// The number of classes after the last round.
    fn class_count(&self) -> usize;

    /// Every birth and death so far, in order.
    fn events(&self) -> &[ClassEvent];
}

impl ClassRecognizer for Recognizer {
    type Input<'a> = &'a [MotionProfile];

    fn round(&mut self, profiles: &[MotionProfile]) -> Vec<usize> {
        self.recluster(profiles)
    }

    fn class_count(&self) -> usize {
        self.classes.len()
    }

    fn events(&self) -> &[ClassEvent] {
        &self.events
    }
}

/// What a [`MixtureRecognizer`] reads each round.
#[derive(Clone, Copy, Debug)]
pub struct MixtureInput<'a> {
    /// Every object's grid likelihood.
    pub population: &'a Population,
    /// Every object's starting features for the first round's split (posterior means).
    pub start: &'a [Vec<f64>],
}

impl ClassRecognizer for MixtureRecognizer {
    type Input<'a> = MixtureInput<'a>;

    fn round(&mut self, input: MixtureInput<'_>) -> Vec<usize> {
        MixtureRecognizer::round(self, input.population, input.start);
        self.assignment(input.population)
            .into_iter()
            .map(|c| self.ids[c])
            .collect()
    }

    fn class_count(&self) -> usize {
        self.classes()
    }

    fn events(&self) -> &[ClassEvent] {
        &self.events
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::discover::recognition::{Criterion, RecognitionSettings};
    use crate::model::mobility::ChannelProfile;

    /// Rounds through the trait: one class, then a second kind arrives and is born, with the
    /// first class's id kept.
    fn rounds<R: ClassRecognizer>(
        r: &mut R,
        inputs: impl IntoIterator<Item = R::Input<'static>>,
    ) -> Vec<Vec<usize>> {
        inputs.into_iter().map(|i| r.round(i)).collect()
    }

    #[test]
    fn a_new_kind_is_born_and_old_ids_are_kept() {
        let quiet = ChannelProfile {
            rate: 0.01,
            mean: 0.0,
            variance: 0.1,
        };
        let profile = |rate: f64, variance: f64| MotionProfile {
            speed: quiet,
            heading: ChannelProfile {
                rate,
                mean: 0.0,
                variance,
            },
            vertical: quiet,
        };
        let mut first: Vec<MotionProfile> = (0..30)
            .map(|i| profile(0.05 + 0.001 * (i % 7) as f64, 0.2 + 0.01 * (i % 5) as f64))
            .collect();
        let one: &'static [MotionProfile] = Box::leak(first.clone().into_boxed_slice());
        first.extend(
            (0..30).map(|i| profile(0.6 + 0.002 * (i % 7) as f64, 8.0 + 0.1 * (i % 5) as f64)),
        );
        let two: &'static [MotionProfile] = Box::leak(first.into_boxed_slice());
        let mut r = Recognizer::new(RecognitionSettings {
            criterion: Criterion::Bic,
            delta: 3,
            initial_classes: 1,
            gamma: crate::model::mobility::GammaParameterisation::ShapeScale,
            seed: 1,
            evidence: 0.0,
        });
        let ids = rounds(&mut r, [one, two]);
        assert_eq!(r.class_count(), 2);
        let old = ids[0][0];
        assert!(ids[1][..30].iter().all(|&c| c == old), "{:?}", ids[1]);
        assert!(ids[1][30..].iter().all(|&c| c != old), "{:?}", ids[1]);
        assert_eq!(
            r.events()
                .iter()
                .filter(|e| matches!(e, ClassEvent::Born { .. }))
                .count(),
            2
        );
    }
}
