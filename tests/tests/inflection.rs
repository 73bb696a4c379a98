//! The tasks crate (which makes training data from replays) and the learn
//! crate (which trains on it) agree on inflection weights and the
//! coefficient, on any label sequence.

use proptest::prelude::*;

proptest! {
    #[test]
    fn tasks_and_learn_agree(trajs in prop::collection::vec(prop::collection::vec(0u32..6, 1..40), 1..6)) {
        let coef_tasks = homeseek_tasks::inflection_coefficient(&trajs).unwrap();
        let as_usize: Vec<Vec<usize>> = trajs.iter().map(|t| t.iter().map(|&a| a as usize).collect()).collect();
        let coef_learn = homeseek_learn::loss::inflection_coefficient(as_usize.iter().map(|t| t.as_slice())).unwrap();
        prop_assert_eq!(coef_tasks, coef_learn);
        for (t, u) in trajs.iter().zip(&as_usize) {
            let a = homeseek_tasks::training_sequence(t.clone(), coef_tasks).weights;
            let b = homeseek_learn::loss::inflection_weights(u, coef_learn as f32);
            prop_assert_eq!(a, b);
        }
    }
}
