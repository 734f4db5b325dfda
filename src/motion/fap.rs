//! The 31 MPEG-4 Facial Animation Parameters that mien implements (seed Table 6.2,
//! docs/faps.md): their numbers, the seed's exact names, neutral values and ranges, and
//! [`FapVector`], one value per FAP.
//!
//! Pure data; what a value *does* to the points is `rig.rs`'s business.

use crate::error::{Error, Place, Result};

/// One of the 31 FAPs. The discriminant is the index into [`FAPS`] and
/// [`FapVector`]; [`Fap::number`] is the MPEG-4 number.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[repr(u8)]
pub enum Fap {
    OpenJaw,
    LowerTMidlip,
    RaiseBMidlip,
    StretchLCornerlip,
    StretchRCornerlip,
    LowerTLipLm,
    LowerTLipRm,
    RaiseBLipLm,
    RaiseBLipRm,
    RaiseLCornerlip,
    RaiseRCornerlip,
    CloseTLEyelid,
    CloseTREyelid,
    CloseBLEyelid,
    CloseBREyelid,
    RaiseLIEyebrow,
    RaiseRIEyebrow,
    RaiseLMEyebrow,
    RaiseRMEyebrow,
    RaiseLOEyebrow,
    RaiseROEyebrow,
    SqueezeLEyebrow,
    SqueezeREyebrow,
    StretchLCornerlipO,
    StretchRCornerlipO,
    LowerTLipLmO,
    LowerTLipRmO,
    RaiseBLipLmO,
    RaiseBLipRmO,
    RaiseLCornerlipO,
    RaiseRCornerlipO,
}

/// Number of FAPs mien implements.
pub const N_FAPS: usize = 31;

/// What the table knows about one FAP.
#[derive(Debug, Clone, Copy)]
pub struct FapInfo {
    pub fap: Fap,
    /// MPEG-4 FAP number.
    pub number: u8,
    /// The seed's name, used in profiles, timelines and `--set`.
    pub name: &'static str,
    /// The value that moves nothing.
    pub neutral: f32,
    /// The seed's range, where it gives one (docs/faps.md).
    pub range: Option<(f32, f32)>,
    /// The 2D-FDP control points (seed Table 6.2).
    pub points: &'static [u8],
    /// The component action it belongs to.
    pub group: Group,
    /// The subject's side it acts on (`None`: the midline).
    pub side: Option<crate::face::Side>,
}

/// The FAP groups (docs/faps.md, docs/expressions.md): the one table the
/// rig, the profiles, the sequencer and validation read them from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Group {
    Jaw,
    UpperInnerLip,
    LowerInnerLip,
    Wide,
    Smile,
    Sneer,
    UpperLid,
    LowerLid,
    BrowRaise,
    BrowSqueeze,
}

impl Group {
    /// The mouth-and-jaw group a viseme defines: jaw, inner lips, wide,
    /// smile and sneer.
    pub fn is_mouth(self) -> bool {
        matches!(
            self,
            Group::Jaw | Group::UpperInnerLip | Group::LowerInnerLip | Group::Wide | Group::Smile | Group::Sneer
        )
    }
    /// What an active viseme takes over from the expression: the mouth
    /// group but the smile (docs/timeline.md).
    pub fn viseme_owns(self) -> bool {
        self.is_mouth() && self != Group::Smile
    }
    pub fn is_lid(self) -> bool {
        matches!(self, Group::UpperLid | Group::LowerLid)
    }
}

const BROW: Option<(f32, f32)> = Some((-1.0, 1.0));
const SQUEEZE: Option<(f32, f32)> = Some((0.5, 1.2));
const LIDS: Option<(f32, f32)> = Some((0.0, 1.2));
const WIDE: Option<(f32, f32)> = Some((0.3, 1.3));
const SMILE: Option<(f32, f32)> = Some((0.7, 1.3));
const SNEER: Option<(f32, f32)> = Some((0.5, 1.5));

macro_rules! fap {
    ($fap:ident, $num:expr, $name:expr, $neutral:expr, $range:expr, $points:expr, $group:ident, $side:ident) => {
        FapInfo {
            fap: Fap::$fap,
            number: $num,
            name: $name,
            neutral: $neutral,
            range: $range,
            points: &$points,
            group: Group::$group,
            side: side!($side),
        }
    };
}

macro_rules! side {
    (L) => {
        Some(crate::face::Side::Left)
    };
    (R) => {
        Some(crate::face::Side::Right)
    };
    (M) => {
        None
    };
}

/// The table, in [`Fap`] order: number, name, neutral, range, points,
/// group, side (one row per FAP, as docs/faps.md lists them).
#[rustfmt::skip]
pub const FAPS: [FapInfo; N_FAPS] = [
    fap!(OpenJaw, 3, "open_jaw", 0.0, Some((0.0, 1.0)), [8, 9, 10], Jaw, M),
    fap!(LowerTMidlip, 4, "lower_t_midlip", 1.0, None, [57], UpperInnerLip, M),
    fap!(RaiseBMidlip, 5, "raise_b_midlip", 1.0, None, [65], LowerInnerLip, M),
    fap!(StretchLCornerlip, 6, "stretch_l_cornerlip", 1.0, WIDE, [55, 63], Wide, L),
    fap!(StretchRCornerlip, 7, "stretch_r_cornerlip", 1.0, WIDE, [51, 59], Wide, R),
    fap!(LowerTLipLm, 8, "lower_t_lip_lm", 1.0, None, [56], UpperInnerLip, L),
    fap!(LowerTLipRm, 9, "lower_t_lip_rm", 1.0, None, [58], UpperInnerLip, R),
    fap!(RaiseBLipLm, 10, "raise_b_lip_lm", 1.0, None, [64], LowerInnerLip, L),
    fap!(RaiseBLipRm, 11, "raise_b_lip_rm", 1.0, None, [66], LowerInnerLip, R),
    fap!(RaiseLCornerlip, 12, "raise_l_cornerlip", 1.0, SMILE, [55, 63], Smile, L),
    fap!(RaiseRCornerlip, 13, "raise_r_cornerlip", 1.0, SMILE, [51, 59], Smile, R),
    fap!(CloseTLEyelid, 19, "close_t_l_eyelid", 1.0, LIDS, [34, 35], UpperLid, L),
    fap!(CloseTREyelid, 20, "close_t_r_eyelid", 1.0, LIDS, [28, 29], UpperLid, R),
    fap!(CloseBLEyelid, 21, "close_b_l_eyelid", 1.0, LIDS, [37, 38], LowerLid, L),
    fap!(CloseBREyelid, 22, "close_b_r_eyelid", 1.0, LIDS, [31, 32], LowerLid, R),
    fap!(RaiseLIEyebrow, 31, "raise_l_i_eyebrow", 0.0, BROW, [24, 25], BrowRaise, L),
    fap!(RaiseRIEyebrow, 32, "raise_r_i_eyebrow", 0.0, BROW, [19, 20], BrowRaise, R),
    fap!(RaiseLMEyebrow, 33, "raise_l_m_eyebrow", 0.0, BROW, [23, 26], BrowRaise, L),
    fap!(RaiseRMEyebrow, 34, "raise_r_m_eyebrow", 0.0, BROW, [18, 21], BrowRaise, R),
    fap!(RaiseLOEyebrow, 35, "raise_l_o_eyebrow", 0.0, BROW, [22], BrowRaise, L),
    fap!(RaiseROEyebrow, 36, "raise_r_o_eyebrow", 0.0, BROW, [17], BrowRaise, R),
    fap!(SqueezeLEyebrow, 37, "squeeze_l_eyebrow", 1.0, SQUEEZE, [24, 25], BrowSqueeze, L),
    fap!(SqueezeREyebrow, 38, "squeeze_r_eyebrow", 1.0, SQUEEZE, [19, 20], BrowSqueeze, R),
    fap!(StretchLCornerlipO, 53, "stretch_l_cornerlip_o", 1.0, WIDE, [55, 63], Wide, L),
    fap!(StretchRCornerlipO, 54, "stretch_r_cornerlip_o", 1.0, WIDE, [51, 59], Wide, R),
    fap!(LowerTLipLmO, 55, "lower_t_lip_lm_o", 0.5, SNEER, [54], Sneer, L),
    fap!(LowerTLipRmO, 56, "lower_t_lip_rm_o", 0.5, SNEER, [52], Sneer, R),
    fap!(RaiseBLipLmO, 57, "raise_b_lip_lm_o", 0.5, SNEER, [62], Sneer, L),
    fap!(RaiseBLipRmO, 58, "raise_b_lip_rm_o", 0.5, SNEER, [60], Sneer, R),
    fap!(RaiseLCornerlipO, 59, "raise_l_cornerlip_o", 1.0, SMILE, [55, 63], Smile, L),
    fap!(RaiseRCornerlipO, 60, "raise_r_cornerlip_o", 1.0, SMILE, [51, 59], Smile, R),
];

impl Fap {
    /// Every FAP, in table order.
    pub fn all() -> impl Iterator<Item = Fap> {
        FAPS.iter().map(|i| i.fap)
    }
    pub fn info(self) -> &'static FapInfo {
        &FAPS[self as usize]
    }
    pub fn number(self) -> u8 {
        self.info().number
    }
    pub fn name(self) -> &'static str {
        self.info().name
    }
    pub fn neutral(self) -> f32 {
        self.info().neutral
    }
    /// Looks a FAP up by its seed name (`open_jaw`) or its number (`F3`, `3`).
    pub fn from_name(name: &str) -> Option<Fap> {
        let n = name.trim();
        if let Some(i) = FAPS.iter().find(|i| i.name == n) {
            return Some(i.fap);
        }
        let digits = n.strip_prefix(['F', 'f']).unwrap_or(n);
        let number: u8 = digits.parse().ok()?;
        FAPS.iter().find(|i| i.number == number).map(|i| i.fap)
    }
    pub fn group(self) -> Group {
        self.info().group
    }
    /// The FAPs of `group` on `side` (any side for `None`), in table order.
    pub fn in_group(group: Group, side: Option<crate::face::Side>) -> impl Iterator<Item = Fap> {
        FAPS.iter()
            .filter(move |i| i.group == group && (side.is_none() || i.side == side))
            .map(|i| i.fap)
    }
    /// All seed names, for hints.
    pub fn names() -> Vec<&'static str> {
        FAPS.iter().map(|i| i.name).collect()
    }
}

/// One value per FAP, in the FAPs' own units (docs/faps.md: a value equal to the
/// FAP's neutral value moves nothing).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FapVector(pub [f32; N_FAPS]);

impl Default for FapVector {
    fn default() -> Self {
        Self::neutral()
    }
}

impl FapVector {
    /// Every FAP at its neutral value.
    pub fn neutral() -> Self {
        let mut v = [0.0; N_FAPS];
        for (slot, info) in v.iter_mut().zip(FAPS.iter()) {
            *slot = info.neutral;
        }
        FapVector(v)
    }
    pub fn get(&self, fap: Fap) -> f32 {
        self.0[fap as usize]
    }
    pub fn set(&mut self, fap: Fap, value: f32) {
        self.0[fap as usize] = value;
    }
    /// The value minus the neutral value.
    pub fn delta(&self, fap: Fap) -> f32 {
        self.get(fap) - fap.neutral()
    }
    /// True when every FAP sits at its neutral value.
    pub fn is_neutral(&self) -> bool {
        Fap::all().all(|f| self.delta(f) == 0.0)
    }
    /// `self` scaled toward neutral: 0 gives neutral, 1 gives `self`, above 1
    /// exaggerates (docs/expressions.md `amount`).
    pub fn scaled(&self, amount: f32) -> Self {
        let mut out = *self;
        for f in Fap::all() {
            out.set(f, f.neutral() + amount * self.delta(f));
        }
        out
    }
    /// Linear blend: `t = 0` gives `self`, `t = 1` gives `other`.
    pub fn lerp(&self, other: &Self, t: f32) -> Self {
        let mut out = *self;
        for (o, (a, b)) in out.0.iter_mut().zip(self.0.iter().zip(other.0.iter())) {
            *o = a + (b - a) * t;
        }
        out
    }
    /// Sets the FAP called `name` (seed name or number) to `value`, as
    /// profiles' `set`, timeline keys' `set` and `--set` write it. An unknown
    /// name (with the closest known one) or a non-finite value is an error at
    /// `place`.
    pub fn set_named(&mut self, name: &str, value: f64, place: Place) -> Result<Fap> {
        let fap = Fap::from_name(name).ok_or_else(|| Error::unknown(place.clone(), "FAP name", name, Fap::names()))?;
        let value = crate::error::finite_f32(value, place, "")?;
        self.set(fap, value);
        Ok(fap)
    }

    /// Applies a `NAME=VALUE` setting (as `--set` takes it); `place` names
    /// where it was written.
    pub fn apply_setting(&mut self, setting: &str, place: Place) -> Result<Fap> {
        let Some((name, value)) = setting.split_once('=') else {
            return Err(Error::bad(place, "expected NAME=VALUE", "e.g. --set open_jaw=0.5"));
        };
        let v: f64 = value.trim().parse().map_err(|_| {
            Error::bad(
                place.clone(),
                format!("{} is not a finite number", crate::error::quote(value)),
                "e.g. --set open_jaw=0.5",
            )
        })?;
        self.set_named(name, v, place)
    }

    /// The FAPs that differ from neutral, with their values.
    pub fn non_neutral(&self) -> impl Iterator<Item = (Fap, f32)> + '_ {
        Fap::all().filter(|f| self.delta(*f) != 0.0).map(|f| (f, self.get(f)))
    }

    /// `self` with every FAP that `top` moves from neutral set to `top`'s
    /// value: an expression held while a viseme or a blink plays over it.
    pub fn under(&self, top: &FapVector) -> FapVector {
        let mut v = *self;
        for (f, x) in top.non_neutral() {
            v.set(f, x);
        }
        v
    }
}

/// The mouth-and-jaw group that a viseme defines ([`Group::is_mouth`]).
pub fn is_mouth(fap: Fap) -> bool {
    fap.group().is_mouth()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_is_in_enum_order_and_has_31_distinct_faps() {
        for (i, info) in FAPS.iter().enumerate() {
            assert_eq!(info.fap as usize, i, "{} out of order", info.name);
        }
        let mut numbers: Vec<u8> = FAPS.iter().map(|i| i.number).collect();
        numbers.dedup();
        assert_eq!(numbers.len(), 31);
        let expected: Vec<u8> = (3..=13).chain(19..=22).chain(31..=38).chain(53..=60).collect();
        assert_eq!(numbers, expected);
    }

    #[test]
    fn groups_and_sides_match_the_numbers() {
        use crate::face::Side;
        for i in &FAPS {
            let expected = match i.number {
                3 => Group::Jaw,
                4 | 8 | 9 => Group::UpperInnerLip,
                5 | 10 | 11 => Group::LowerInnerLip,
                6 | 7 | 53 | 54 => Group::Wide,
                12 | 13 | 59 | 60 => Group::Smile,
                19 | 20 => Group::UpperLid,
                21 | 22 => Group::LowerLid,
                31..=36 => Group::BrowRaise,
                37 | 38 => Group::BrowSqueeze,
                55..=58 => Group::Sneer,
                n => panic!("F{n} is not one of mien's"),
            };
            assert_eq!(i.group, expected, "{}", i.name);
            // The seed's names say the side: _l_ / _lm the subject's left.
            let side = if i.name.contains("_l_") || i.name.contains("_lm") {
                Some(Side::Left)
            } else if i.name.contains("_r_") || i.name.contains("_rm") {
                Some(Side::Right)
            } else {
                None
            };
            assert_eq!(i.side, side, "{}", i.name);
        }
        // The rig reads every lid's and brow's side.
        assert!(
            FAPS.iter()
                .filter(|i| i.group.is_lid() || i.group == Group::BrowRaise)
                .all(|i| i.side.is_some())
        );
    }

    #[test]
    fn names_and_numbers_resolve() {
        assert_eq!(Fap::from_name("open_jaw"), Some(Fap::OpenJaw));
        assert_eq!(Fap::from_name("F56"), Some(Fap::LowerTLipRmO));
        assert_eq!(Fap::from_name("38"), Some(Fap::SqueezeREyebrow));
        assert_eq!(Fap::from_name("F14"), None);
        assert_eq!(Fap::from_name("open_jaws"), None);
    }

    #[test]
    fn a_vector_under_another_takes_what_that_one_moves_and_keeps_the_rest() {
        let mut held = FapVector::neutral();
        held.set(Fap::OpenJaw, 0.2);
        held.set(Fap::LowerTLipRmO, 1.2);
        let mut top = FapVector::neutral();
        top.set(Fap::OpenJaw, 0.7);
        let v = held.under(&top);
        assert_eq!(v.get(Fap::OpenJaw), 0.7, "what the top moves is the top's");
        assert_eq!(v.get(Fap::LowerTLipRmO), 1.2, "what it leaves neutral is kept");
        assert_eq!(held.under(&FapVector::neutral()), held);
        assert_eq!(FapVector::neutral().under(&held), held);
    }

    #[test]
    fn scaling_hits_neutral_and_profile() {
        let mut v = FapVector::neutral();
        v.set(Fap::OpenJaw, 0.6);
        v.set(Fap::LowerTLipRmO, 1.2);
        assert!(v.scaled(0.0).is_neutral());
        assert_eq!(v.scaled(1.0), v);
        assert!((v.scaled(0.5).get(Fap::LowerTLipRmO) - 0.85).abs() < 1e-6);
    }
}
