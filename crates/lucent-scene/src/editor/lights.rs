//! Light edits: a JSON merge patch into one `KHR_lights_punctual` light definition.

use serde_json::Value;

use super::materials::merge_patch;
use super::{EditReport, Undo};
use crate::error::{Result, SceneError};
use crate::extensions;
use crate::scene::Scene;

impl Scene {
    pub(super) fn edit_light(&mut self, light: usize, patch: &Value) -> Result<(EditReport, Undo)> {
        let doc = &mut self.model.doc;
        let Some(old) = extensions::light_json(doc, light).cloned() else {
            return Err(SceneError::Edit(format!("light {light} does not exist")));
        };
        let mut new = old.clone();
        merge_patch(&mut new, patch);
        extensions::lights_json_mut(doc)[light] = new;
        // Checked as the loader checks the definitions: a type the renderers know, a spot
        // light's cone angles in order.
        if let Err(e) = extensions::decode_lights(doc) {
            extensions::lights_json_mut(doc)[light] = old;
            return Err(SceneError::Edit(format!(
                "light {light}: invalid after the patch: {e}"
            )));
        }
        self.refresh_lights();
        Ok((EditReport::default(), Undo::Light { light, old }))
    }

    pub(super) fn revert_light(&mut self, light: usize, old: Value) -> Result<()> {
        extensions::lights_json_mut(&mut self.model.doc)[light] = old;
        self.refresh_lights();
        Ok(())
    }

    /// After a light definition changed: the lights are uploaded again on the next sync.
    fn refresh_lights(&mut self) {
        let doc = self.pose.render_doc(&self.model.doc);
        self.view.lights_changed(doc);
    }
}
