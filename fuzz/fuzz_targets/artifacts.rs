//! Every artifact reader: the first byte chooses the kind, the rest is the file. Each reader
//! is the envelope check (`kind`, `schema_version`), the strict wire type and the domain
//! validation that the command-line reader runs after it; any bytes give a value or an
//! `InputError`, never a panic.
#![no_main]

use libfuzzer_sys::fuzz_target;
use std::path::Path;
use std::sync::OnceLock;
use xytable::io::artifact::parse_artifact;
use xytable::io::{bound, campaign, controller, design, model, plant, run, statespace, weights};

/// The example plant, for the campaign reader (which expands springs against a plant).
fn example_plant() -> &'static xytable::sim::Plant {
    static PLANT: OnceLock<xytable::sim::Plant> = OnceLock::new();
    PLANT.get_or_init(|| {
        let text = include_bytes!("../../examples/xytable.json");
        let wire: plant::PlantWire =
            parse_artifact(text, "plant", plant::PLANT_VERSIONS).expect("the example plant reads");
        wire.to_plant().expect("the example plant is valid")
    })
}

fuzz_target!(|data: &[u8]| {
    let Some((&which, bytes)) = data.split_first() else {
        return;
    };
    match which % 11 {
        0 => {
            if let Ok(w) = parse_artifact::<statespace::StateSpaceWire>(
                bytes,
                "statespace",
                statespace::STATESPACE_VERSIONS,
            ) {
                let _ = w.to_statespace();
            }
        }
        1 => {
            if let Ok(w) = parse_artifact::<statespace::GeneralizedPlantWire>(
                bytes,
                "generalized_plant",
                statespace::STATESPACE_VERSIONS,
            ) {
                let _ = w.to_plant();
            }
        }
        2 => {
            if let Ok(w) = parse_artifact::<controller::ControllerWire>(
                bytes,
                "controller",
                controller::CONTROLLER_VERSIONS,
            ) {
                let _ = w.to_controller();
            }
        }
        3 => {
            if let Ok(w) = parse_artifact::<plant::PlantWire>(bytes, "plant", plant::PLANT_VERSIONS)
            {
                let _ = w.to_plant();
            }
        }
        4 => {
            if let Ok(w) = parse_artifact::<campaign::CampaignWire>(
                bytes,
                "campaign",
                campaign::CAMPAIGN_VERSIONS,
            ) {
                // References are read relative to a folder that does not exist.
                let _ = w.to_campaign(example_plant(), Path::new("/nonexistent/xytable-fuzz"));
            }
        }
        5 => {
            if let Ok(w) = parse_artifact::<bound::BoundWire>(bytes, "bound", bound::BOUND_VERSIONS)
            {
                let _ = w.nominal_statespace();
            }
        }
        6 => {
            if let Ok(w) = parse_artifact::<model::ModelWire>(bytes, "model", model::MODEL_VERSIONS)
            {
                let _ = w.to_bound_model("fuzz.json");
            }
        }
        7 => {
            if let Ok(w) = parse_artifact::<weights::WeightsSpecWire>(
                bytes,
                "weights_spec",
                weights::WEIGHTS_VERSIONS,
            ) {
                let _ = w.to_spec();
            }
        }
        8 => {
            if let Ok(w) =
                parse_artifact::<weights::WeightsWire>(bytes, "weights", weights::WEIGHTS_VERSIONS)
            {
                let _ = w.to_weights();
            }
        }
        9 => {
            if let Ok(w) =
                parse_artifact::<design::DesignWire>(bytes, "design", design::DESIGN_VERSIONS)
            {
                let _ = w.controller_statespace();
            }
        }
        _ => {
            let _ = parse_artifact::<run::RunWire>(bytes, "run", run::RUN_VERSIONS);
        }
    }
});
