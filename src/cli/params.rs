//! `kanagawa params`: the parameter table, as presets, `--set` and the
//! editor's controls know it.

use clap::Args;

use crate::params::{PARAMS, ParamGroup, ParamKind};
use crate::sequence::Dimension;

#[derive(Args, Debug)]
pub struct ParamsArgs {
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Instead of the table: take the look's colours from a reference
    /// picture (PNG or JPEG) and print them as `--set` arguments (water
    /// fill and line, background, foam, crest, bubbles, streak, wall
    /// bands; README "A palette from a picture").
    #[arg(long, value_name = "IMAGE")]
    pub palette_from: Option<std::path::PathBuf>,
}

fn default_text(kind: &ParamKind) -> String {
    let two = kind.default_for(Dimension::Two);
    let three = kind.default_for(Dimension::Three);
    let show = |v: crate::params::ParamValue| match (v, kind) {
        (crate::params::ParamValue::Choice(i), ParamKind::Choice { options, .. }) => {
            options[i].to_string()
        }
        (v, _) => v.to_string(),
    };
    if two == three {
        show(two)
    } else {
        format!("{} (3D: {})", show(two), show(three))
    }
}

pub fn run(args: ParamsArgs) -> anyhow::Result<()> {
    if let Some(path) = &args.palette_from {
        let palette = crate::palette::palette_from_file(path)?;
        let values = palette.assignments();
        if args.json {
            let map: serde_json::Map<String, serde_json::Value> = values
                .iter()
                .map(|(k, c)| (k.to_string(), serde_json::Value::String(c.to_string())))
                .collect();
            println!("{}", serde_json::to_string_pretty(&map)?);
        } else {
            let sets: Vec<String> = values
                .iter()
                .map(|(k, c)| format!("--set {k}={c}"))
                .collect();
            println!("{}", sets.join(" "));
        }
        return Ok(());
    }
    if args.json {
        let rows: Vec<serde_json::Value> = PARAMS
            .iter()
            .map(|s| {
                serde_json::json!({
                    "key": s.key, "group": s.group.key(), "label": s.label, "unit": s.unit,
                    "default": default_text(&s.kind), "range": s.kind.range_text(), "description": s.description.trim(),
                })
            })
            .collect();
        println!("{}", serde_json::to_string_pretty(&rows)?);
        return Ok(());
    }
    for group in ParamGroup::ALL {
        println!(
            "[{}]  (a change invalidates: {})",
            group.key(),
            match group {
                ParamGroup::State => "the visual state from the first frame",
                ParamGroup::Shape => "the primitives of the shown frame",
                ParamGroup::Look => "the image only",
            }
        );
        for s in PARAMS.iter().filter(|s| s.group == group) {
            let unit = if s.unit.is_empty() {
                String::new()
            } else {
                format!(" {}", s.unit)
            };
            println!(
                "  {:<22} {:<24} {:<28} {}",
                s.key,
                format!("{}{unit}", default_text(&s.kind)),
                s.kind.range_text(),
                s.description.trim()
            );
        }
        println!();
    }
    Ok(())
}
