//! The studio's component sliders: the seed's four groups of component
//! actions (its Figure 6.5) — brows, eyelids, lips, jaw and mouth — each a
//! slider that sets the FAPs it stands for to one value, with the FCAD
//! states of `profiles/states.toml` marked on it. Data only; the page
//! draws them and `FapInfo::unit` labels the "all FAPs" panel.

use serde::Serialize;

use crate::face::Side;
use crate::motion::fap::{Fap, Group};

/// One slider.
#[derive(Debug, Clone, Serialize)]
pub struct Component {
    /// brows, eyelids, lips or jaw (the seed's four groups).
    pub group: &'static str,
    pub label: String,
    /// The FAPs it sets, by seed name.
    pub faps: Vec<&'static str>,
    pub min: f32,
    pub max: f32,
    pub step: f32,
    /// Named states on the scale (FCAD, docs/expressions.md).
    pub marks: Vec<(&'static str, f32)>,
    /// The value that moves nothing (the picture as it is).
    pub neutral: f32,
    /// What the slider does, in words: its FAPs, their range and neutral.
    pub tooltip: String,
}

fn of(group: Group, side: Option<Side>) -> Vec<&'static str> {
    Fap::in_group(group, side).map(Fap::name).collect()
}

fn component(
    group: &'static str,
    label: &str,
    faps: Vec<&'static str>,
    (min, max): (f32, f32),
    marks: &[(&'static str, f32)],
) -> Component {
    let first = Fap::from_name(faps[0]).expect("a component's FAPs are in the table");
    let neutral = first.neutral();
    let named = |v: f32| {
        marks
            .iter()
            .find(|m| (m.1 - v).abs() < 1e-6)
            .map_or(String::new(), |m| format!(" ({})", m.0))
    };
    let numbers: Vec<String> = faps
        .iter()
        .filter_map(|f| Fap::from_name(f))
        .map(|f| format!("F{}", f.number()))
        .collect();
    let tooltip = format!(
        "{label}: sets {} ({}). From {min} on the left to {max} on the right; {neutral}{} leaves the picture as it is.",
        numbers.join(", "),
        faps.join(", "),
        named(neutral)
    );
    Component {
        group,
        label: label.to_string(),
        faps,
        min,
        max,
        step: 0.01,
        marks: marks.to_vec(),
        neutral,
        tooltip,
    }
}

/// Every slider, in the page's order. Ranges reach a little past the
/// seed's so that a pose can be exaggerated, as `--amount` does.
pub fn all() -> Vec<Component> {
    use Group::*;
    let (l, r) = (Some(Side::Left), Some(Side::Right));
    let brow = [("down", -1.0), ("mid", 0.0), ("up", 1.0)];
    let squeeze = [("together", 0.5), ("relaxed", 1.0), ("apart", 1.2)];
    let lids = [("shut", 0.0), ("squint", 0.3), ("open", 1.0), ("wide", 1.2)];
    let mut v = Vec::new();
    for (side, name) in [(l, "left"), (r, "right")] {
        v.push(component(
            "brows",
            &format!("raise ({name})"),
            of(BrowRaise, side),
            (-1.5, 1.5),
            &brow,
        ));
        v.push(component(
            "brows",
            &format!("squeeze ({name})"),
            of(BrowSqueeze, side),
            (0.3, 1.4),
            &squeeze,
        ));
    }
    for (side, name) in [(l, "left"), (r, "right")] {
        v.push(component(
            "eyelids",
            &format!("upper lid ({name})"),
            of(UpperLid, side),
            (0.0, 1.3),
            &lids,
        ));
        v.push(component(
            "eyelids",
            &format!("lower lid ({name})"),
            of(LowerLid, side),
            (0.0, 1.3),
            &lids,
        ));
    }
    v.push(component(
        "lips",
        "pucker / wide",
        of(Wide, None),
        (0.2, 1.5),
        &[("pucker", 0.3), ("light pucker", 0.7), ("middle", 1.0), ("wide", 1.3)],
    ));
    let smile = [("frown", 0.7), ("middle", 1.0), ("smile", 1.3)];
    let sneer = [("relax", 0.5), ("middle", 1.0), ("sneer", 1.5)];
    for (side, name) in [(l, "left"), (r, "right")] {
        v.push(component(
            "lips",
            &format!("frown / smile ({name})"),
            of(Smile, side),
            (0.4, 1.6),
            &smile,
        ));
    }
    for (side, name) in [(l, "left"), (r, "right")] {
        v.push(component(
            "lips",
            &format!("sneer ({name})"),
            of(Sneer, side),
            (0.5, 2.0),
            &sneer,
        ));
    }
    v.push(component(
        "jaw",
        "open jaw",
        of(Jaw, None),
        (0.0, 1.2),
        &[("shut", 0.0), ("ah", 0.6), ("wide", 1.0)],
    ));
    v.push(component(
        "jaw",
        "inner upper lip",
        of(UpperInnerLip, None),
        (-0.5, 2.0),
        &[("lifted", 0.0), ("as drawn", 1.0), ("closed", 2.0)],
    ));
    v.push(component(
        "jaw",
        "inner lower lip",
        of(LowerInnerLip, None),
        (-1.5, 2.0),
        &[("dropped", -0.6), ("as drawn", 1.0), ("closed", 2.0)],
    ));
    v
}

/// The unit one step of `f`'s value moves its points by (docs/faps.md).
pub fn unit(f: Fap) -> &'static str {
    match f.group() {
        Group::BrowRaise => "× k_brow × BRH",
        Group::BrowSqueeze => "× neutral gap to the midline",
        Group::UpperLid | Group::LowerLid => "× neutral opening",
        Group::Wide => "× neutral corner offset",
        Group::Smile => "× k_smile × MH (from 1)",
        Group::Sneer => "× k_sneer × SNS (from 0.5)",
        Group::Jaw => "× MNS",
        Group::UpperInnerLip | Group::LowerInnerLip => "× k_lip × LIPS below 1; 2 closes the drawn gap",
    }
}
