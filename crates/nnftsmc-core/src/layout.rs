//! Plain-data layouts of the core's data, each defined once next to its type: [`Scenario::layout`] (a
//! scenario's values and tables) and [`Segment::layout`] (a signal's segment). A layout is an array of
//! [`Field`]s — a value's key path, whether it may be left out, and its [`Slot`]: its shape and where it lives
//! in the struct. The binding's codec (Python's dict layout) decodes and encodes by walking them, and exports
//! them (`SCENARIO_LAYOUT`, `SEGMENT_LAYOUT`) for the Python package's dataclasses and TOML reader.
//!
//! [`Scenario::layout`]: crate::scenario::Scenario::layout
//! [`Segment::layout`]: crate::trajectory::Segment::layout

use crate::state::DisturbanceKind;
use crate::trajectory::Signal;
use crate::{Real, Vec3};

/// Where one value of a layout lives in its struct, and its shape.
#[derive(Debug)]
pub enum Slot<'a> {
    /// A number.
    Number(&'a mut Real),
    /// Exactly three numbers.
    Vector(&'a mut Vec3),
    /// Exactly three numbers, each its own field (a segment's `sin`: amplitude, frequency, phase).
    Triple([&'a mut Real; 3]),
    /// Three numbers, or one for the three axes.
    Broadcast(&'a mut Vec3),
    /// A flag.
    Flag(&'a mut bool),
    /// A piecewise [`Signal`].
    Signal(&'a mut Signal),
    /// Three signals, one per axis.
    Signals(&'a mut [Signal; 3]),
    /// A [`DisturbanceKind`].
    Kind(&'a mut DisturbanceKind),
    /// A rotor index (0 to 3; [`Uncertainty::validate`](crate::Uncertainty::validate) checks the range).
    Rotor(&'a mut usize),
}

impl Slot<'_> {
    /// The shape's name, as the binding exports it (`SCENARIO_LAYOUT`).
    pub fn shape(&self) -> &'static str {
        match self {
            Slot::Number(_) => "number",
            Slot::Vector(_) => "vector",
            Slot::Triple(_) => "triple",
            Slot::Broadcast(_) => "broadcast",
            Slot::Flag(_) => "flag",
            Slot::Signal(_) => "signal",
            Slot::Signals(_) => "signals",
            Slot::Kind(_) => "kind",
            Slot::Rotor(_) => "rotor",
        }
    }
}

/// One value of a layout.
#[derive(Debug)]
pub struct Field<'a> {
    /// Its keys from the top level: `["duration"]`, `["initial", "position"]`,
    /// `["uncertainty", "rotor_loss", "rotor"]`, a segment's `["sin"]`. Every key but the last names a table;
    /// the joined path (`initial.position`) names the value in errors.
    pub path: &'static [&'static str],
    /// The data may leave it out, keeping the struct's `Default` value (the uncertainty's parts: none; a
    /// segment's coefficients: 0); every other value is required, so that a typo cannot silently zero one.
    pub optional: bool,
    /// Where it lives.
    pub slot: Slot<'a>,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::Scenario;
    use crate::trajectory::Segment;

    /// Each path once, each table's values together (a codec meets each table once) and optional or not as
    /// a whole (a codec may skip an absent optional table), no value named like a table.
    fn check_paths(layout: &[Field<'_>]) {
        for (i, a) in layout.iter().enumerate() {
            assert!(
                layout[..i].iter().all(|b| b.path != a.path),
                "{:?} twice",
                a.path
            );
            let table = &a.path[..a.path.len() - 1];
            if let Some(j) = layout[..i].iter().position(|b| b.path.starts_with(table)) {
                assert!(
                    layout[j..i].iter().all(|b| b.path.starts_with(table)),
                    "{:?}",
                    a.path
                );
            }
            assert!(layout
                .iter()
                .all(|b| !b.path[..b.path.len() - 1].starts_with(a.path)));
            if a.path.len() > 1 {
                let kin = layout
                    .iter()
                    .filter(|b| b.path.len() > 1 && b.path[0] == a.path[0]);
                assert!(
                    kin.into_iter().all(|b| b.optional == a.optional),
                    "{:?}",
                    a.path
                );
            }
        }
    }

    #[test]
    fn the_layouts_name_each_value_once_and_group_each_table() {
        check_paths(&Scenario::default().layout());
        check_paths(&Segment::default().layout());
    }

    /// Writes the `i`-th distinct value through `slot`.
    fn put(i: usize, slot: Slot<'_>) {
        let v = (i + 1) as Real;
        match slot {
            Slot::Number(x) => *x = v,
            Slot::Vector(x) | Slot::Broadcast(x) => *x = Vec3::repeat(v),
            Slot::Triple(x) => x.into_iter().for_each(|x| *x = v),
            Slot::Flag(x) => *x = !*x,
            Slot::Signal(x) => *x = Signal::constant(v),
            Slot::Signals(x) => *x = [Signal::constant(v); 3],
            Slot::Kind(x) => *x = DisturbanceKind::Acceleration,
            Slot::Rotor(x) => *x = i,
        }
    }

    /// Whether `slot` holds what [`put`] wrote as the `i`-th value (flags: set from their default).
    fn holds(i: usize, slot: Slot<'_>) -> bool {
        let v = (i + 1) as Real;
        match slot {
            Slot::Number(x) => *x == v,
            Slot::Vector(x) | Slot::Broadcast(x) => *x == Vec3::repeat(v),
            Slot::Triple(x) => x.into_iter().all(|x| *x == v),
            Slot::Flag(x) => *x,
            Slot::Signal(x) => *x == Signal::constant(v),
            Slot::Signals(x) => *x == [Signal::constant(v); 3],
            Slot::Kind(x) => *x == DisturbanceKind::Acceleration,
            Slot::Rotor(x) => *x == i,
        }
    }

    #[test]
    fn each_slot_of_a_layout_is_a_field_of_its_own() {
        // a distinct value through each slot, then each read back: no two slots share a field
        let mut s = Scenario::default();
        s.layout()
            .into_iter()
            .enumerate()
            .for_each(|(i, f)| put(i, f.slot));
        for (i, f) in s.layout().into_iter().enumerate() {
            assert!(holds(i, f.slot), "{:?}", f.path);
        }
        let mut seg = Segment::default();
        seg.layout()
            .into_iter()
            .enumerate()
            .for_each(|(i, f)| put(i, f.slot));
        for (i, f) in seg.layout().into_iter().enumerate() {
            assert!(holds(i, f.slot), "{:?}", f.path);
        }
    }
}
