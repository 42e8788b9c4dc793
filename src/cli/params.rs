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
