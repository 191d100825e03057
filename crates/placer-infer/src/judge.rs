//! What judges a placement: the classifier, or several classifiers
//! averaged. A model folder's `classifier/` is the first; `judges/1/`,
//! `judges/2/`, … ([`crate::layout::ModelDir::judges`]) are classifiers of
//! the same recipe trained with other seeds, whose real-probabilities are
//! averaged. Classifiers of two seeds accept different wrong relaxations
//! (one a dining chair at any side of its table, another a chair anywhere
//! along a wall); whether their mean accepts fewer is measured, not
//! assumed (docs/results.md, "Judges and draws").

use std::path::Path;

use placer_model::{Classifier, SceneInput};

use crate::InferError;
use crate::layout::ModelDir;

#[derive(Debug, Clone)]
pub struct Judge {
    /// Never empty: `classifier/` first.
    classifiers: Vec<Classifier>,
}

impl Judge {
    /// One classifier alone.
    pub fn one(classifier: Classifier) -> Judge {
        Judge {
            classifiers: vec![classifier],
        }
    }

    /// `classifier` and the further classifiers averaged with it.
    pub fn with(classifier: Classifier, further: Vec<Classifier>) -> Judge {
        let mut classifiers = vec![classifier];
        classifiers.extend(further);
        Judge { classifiers }
    }

    /// The folder's judge: `classifier/` and `judges/1/`, … where present;
    /// `None` in a folder without `classifier/`. A further judge without
    /// `classifier/` is an error, not a silent judge of fewer.
    pub fn load(dir: &ModelDir) -> Result<Option<Judge>, InferError> {
        let further = dir.judges();
        if !dir.classifier().is_dir() {
            return match further.first() {
                Some(d) => Err(InferError::Config(format!(
                    "{}: a further judge without classifier/",
                    d.display()
                ))),
                None => Ok(None),
            };
        }
        let load = |d: &Path| Classifier::load(d).map_err(InferError::from);
        let first = load(&dir.classifier())?;
        let further = further.iter().map(|d| load(d)).collect::<Result<_, _>>()?;
        Ok(Some(Judge::with(first, further)))
    }

    /// How many classifiers are averaged (at least one).
    pub fn count(&self) -> usize {
        self.classifiers.len()
    }

    /// The mean over the classifiers of the probability that each scene's
    /// query placement is real, batched.
    pub fn score(&self, scenes: &[SceneInput]) -> Result<Vec<f32>, InferError> {
        let mut sum = vec![0.0f32; scenes.len()];
        for classifier in &self.classifiers {
            for (s, p) in sum.iter_mut().zip(classifier.score(scenes)?) {
                *s += p;
            }
        }
        let n = self.classifiers.len() as f32;
        Ok(sum.into_iter().map(|s| s / n).collect())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::score::tests::input;
    use placer_model::{ClassifierConfig, backend};

    #[test]
    fn a_judge_of_several_averages_their_probabilities() {
        let device = backend::inference_device();
        let make = || Classifier::new(ClassifierConfig::new(4), &device);
        let (a, b) = (make(), make());
        let scenes = [input(0.1, 1), input(0.7, 1)];
        let pa = a.score(&scenes).unwrap();
        let pb = b.score(&scenes).unwrap();
        assert_ne!(pa, pb, "two initialisations judge differently");
        let both = Judge::with(a.clone(), vec![b]);
        assert_eq!(both.count(), 2);
        let mean = both.score(&scenes).unwrap();
        for i in 0..2 {
            assert!((mean[i] - (pa[i] + pb[i]) / 2.0).abs() < 1e-6);
        }
        assert_eq!(Judge::one(a).score(&scenes).unwrap(), pa);
    }
}
