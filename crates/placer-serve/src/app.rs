//! What one server holds: the scenes it lists, the model it suggests with
//! and the folder annotations go to.

use std::collections::HashMap;
use std::path::PathBuf;

use placer_scene::Scene;
use placer_synth::LoadedModel;

/// A listed scene and where it came from (`train`, `val`, or a file name).
pub struct Listed {
    pub scene: Scene,
    pub source: String,
}

pub struct App {
    scenes: Vec<Listed>,
    by_id: HashMap<String, usize>,
    pub model: LoadedModel,
    /// Where `POST /api/annotations` writes; `None`: annotating is off.
    pub annotations: Option<PathBuf>,
    /// What the model is, for the page (`<shipped model>` or its folder).
    pub model_name: String,
}

impl App {
    /// An app over `scenes`; of scenes sharing an id the first is listed,
    /// and the ids left out are returned (to be told once at start).
    pub fn new(
        scenes: Vec<Listed>,
        model: LoadedModel,
        model_name: String,
        annotations: Option<PathBuf>,
    ) -> (App, Vec<String>) {
        let mut by_id = HashMap::new();
        let mut kept = Vec::new();
        let mut repeated = Vec::new();
        for listed in scenes {
            if by_id.contains_key(&listed.scene.id) {
                repeated.push(listed.scene.id.clone());
                continue;
            }
            by_id.insert(listed.scene.id.clone(), kept.len());
            kept.push(listed);
        }
        let app = App {
            scenes: kept,
            by_id,
            model,
            annotations,
            model_name,
        };
        (app, repeated)
    }

    pub fn scenes(&self) -> &[Listed] {
        &self.scenes
    }

    pub fn scene(&self, id: &str) -> Option<&Scene> {
        self.by_id.get(id).map(|&i| &self.scenes[i].scene)
    }
}
