//! The one table of a gear's parameters, and the one naming scheme for them.
//!
//! Every numeric field of a gear config (the three gear angles, the planet angles,
//! body, bearing and mesh fields) has one [`Param`] row here: its name as the
//! config writes it, its unit in the config (SI, angles in deg), its bound, its
//! default and a one-line description. [`crate::Layout::check`] and the slot names
//! ([`crate::Layout::names`]) are driven by it, and `_core.parameter_table()` hands
//! it to Python, whose config validation, flat packing and parameter paths read it
//! (`python/planetmodes/parameters.py`).
//!
//! Parameter paths (the user syntax of the studies, used for slot names and errors):
//! `helix_angle_deg`, `planet_angles_deg@2`, `sun.mass`, `carrier.bearings[1].radial`,
//! `planet.polar_inertia@3`, `planet.bearings[0].radial@2`, `sun_mesh.stiffness@1`.
//! Planets are 1-based after `@`; bearings are 0-based. A slot holds the SI value
//! (angles in rad); errors quote the value in the config unit (deg).

/// What values a field admits.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Bound {
    /// `> 0`
    Positive,
    /// `>= 0`
    NonNegative,
    /// any finite number
    Finite,
    /// strictly inside `(low, high)`, in the config unit
    Open { low: f64, high: f64 },
}

impl Bound {
    /// The bound's kind as the config validation names it.
    pub fn kind(self) -> &'static str {
        match self {
            Bound::Positive => "positive",
            Bound::NonNegative => "nonneg",
            Bound::Finite => "finite",
            Bound::Open { .. } => "range",
        }
    }

    /// The rule as error messages state it: "must be > 0", "must be in (0, 90)".
    pub fn rule(self) -> String {
        match self {
            Bound::Positive => "must be > 0".into(),
            Bound::NonNegative => "must be >= 0".into(),
            Bound::Finite => "must be finite".into(),
            Bound::Open { low, high } => format!("must be in ({low}, {high})"),
        }
    }
}

/// What a config that omits a field means.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Omitted {
    /// the field must be given
    Required,
    /// this value
    Value(f64),
    /// planets equally spaced, planet 1 at 0
    EquallySpaced,
}

impl Omitted {
    /// The default value, if it is one number.
    pub fn value(self) -> Option<f64> {
        match self {
            Omitted::Value(v) => Some(v),
            _ => None,
        }
    }
}

/// Which part of a gear a field belongs to (and so how many slots it has).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Group {
    /// one per gear (top-level angles)
    Gear,
    /// one per planet (`planet_angles_deg`)
    PlanetAngle,
    /// one per body (sun, ring, carrier, planet i)
    Body,
    /// one per bearing of a body
    Bearing,
    /// one per sun-planet and per ring-planet mesh
    Mesh,
}

impl Group {
    pub fn name(self) -> &'static str {
        match self {
            Group::Gear => "gear",
            Group::PlanetAngle => "planet_angle",
            Group::Body => "body",
            Group::Bearing => "bearing",
            Group::Mesh => "mesh",
        }
    }
}

/// One row of the parameter table.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Param {
    /// the field's key as the config writes it
    pub name: &'static str,
    pub group: Group,
    /// SI unit in the config ("deg" for angles, whose slots hold rad)
    pub unit: &'static str,
    pub bound: Bound,
    /// what omitting the field means
    pub default: Omitted,
    /// the config tables that have the field (body, bearing and mesh fields; the
    /// carrier has no base radius); empty for top-level fields
    pub tables: &'static [&'static str],
    pub description: &'static str,
}

/// How a field enters the structural rank of the springs ([`Param::rank_role`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RankRole {
    Stiffness,
    Inertia,
    Geometry,
}

/// Unit of the config angles (their slots hold rad).
pub const DEG: &str = "deg";

impl Param {
    /// Whether the config gives the field in deg (and the slot holds rad).
    pub fn is_angle(&self) -> bool {
        self.unit == DEG
    }

    /// A slot value (SI, rad) in the config unit (deg for angles).
    pub fn to_config(&self, slot_value: f64) -> f64 {
        if self.is_angle() { slot_value.to_degrees() } else { slot_value }
    }

    /// Whether a finite slot value satisfies the bound (angle bounds compared in rad,
    /// converted as `math.radians` converts the config value).
    pub fn admits(&self, v: f64) -> bool {
        let slot = |c: f64| if self.is_angle() { c.to_radians() } else { c };
        match self.bound {
            Bound::Positive => v > 0.0,
            Bound::NonNegative => v >= 0.0,
            Bound::Finite => v.is_finite(),
            Bound::Open { low, high } => v > slot(low) && v < slot(high),
        }
    }

    /// How the field enters the structural rank of the springs (the rigid-body count):
    /// a stiffness only by whether it is zero, a mass or inertia not at all, every other
    /// field (angles, radii, positions) through the geometry of the spring rows.
    pub fn rank_role(&self) -> RankRole {
        match self.unit {
            "N/m" | "N m/rad" => RankRole::Stiffness,
            "kg" | "kg m^2" => RankRole::Inertia,
            _ => RankRole::Geometry,
        }
    }

    /// Whether the config table `table` ("sun", ..., "sun_mesh") has this field.
    pub fn in_table(&self, table: &str) -> bool {
        self.tables.contains(&table)
    }
}

const BODIES: &[&str] = &["sun", "ring", "carrier", "planet"];
const GEARS: &[&str] = &["sun", "ring", "planet"];
const MESHES: &[&str] = &["sun_mesh", "ring_mesh"];

const fn row(name: &'static str, group: Group, unit: &'static str, bound: Bound, default: Omitted, tables: &'static [&'static str], description: &'static str) -> Param {
    Param { name, group, unit, bound, default, tables, description }
}

const REQUIRED: Omitted = Omitted::Required;
const ZERO: Omitted = Omitted::Value(0.0);

/// The three top-level angles, in slot order ([`GearAngle`]).
pub const GEAR: [Param; 3] = [
    row("sun_pressure_angle_deg", Group::Gear, DEG, Bound::Open { low: 0.0, high: 90.0 }, REQUIRED, &[], "sun-planet pressure angle"),
    row("ring_pressure_angle_deg", Group::Gear, DEG, Bound::Open { low: 0.0, high: 90.0 }, REQUIRED, &[], "ring-planet pressure angle"),
    row("helix_angle_deg", Group::Gear, DEG, Bound::Open { low: -90.0, high: 90.0 }, REQUIRED, &[], "base helix angle"),
];

/// The planet angles (one slot per planet).
pub const PLANET_ANGLE: Param =
    row("planet_angles_deg", Group::PlanetAngle, DEG, Bound::Finite, Omitted::EquallySpaced, &[], "planet positions about the axis, planet 1 first");

/// Fields of one body, in slot order ([`BodyField`]).
pub const BODY: [Param; 5] = [
    row("base_radius", Group::Body, "m", Bound::Positive, REQUIRED, GEARS, "base circle radius"),
    row("mass", Group::Body, "kg", Bound::Positive, REQUIRED, BODIES, "mass"),
    row("tilt_inertia", Group::Body, "kg m^2", Bound::Positive, REQUIRED, BODIES, "moment of inertia about a diameter"),
    row("polar_inertia", Group::Body, "kg m^2", Bound::Positive, REQUIRED, BODIES, "moment of inertia about the gear axis"),
    row("mass_center", Group::Body, "m", Bound::Finite, ZERO, BODIES, "axial position of the mass centre"),
];

/// Fields of one bearing, in slot order ([`BearingField`]).
pub const BEARING: [Param; 5] = [
    row("axial_position", Group::Bearing, "m", Bound::Finite, REQUIRED, BODIES, "axial position of the bearing"),
    row("radial", Group::Bearing, "N/m", Bound::NonNegative, ZERO, BODIES, "radial stiffness (each in-plane direction)"),
    row("axial", Group::Bearing, "N/m", Bound::NonNegative, ZERO, BODIES, "axial stiffness"),
    row("tilt", Group::Bearing, "N m/rad", Bound::NonNegative, ZERO, BODIES, "tilt stiffness (about each diameter)"),
    row("torsional", Group::Bearing, "N m/rad", Bound::NonNegative, ZERO, BODIES, "torsional stiffness (about the axis)"),
];

/// Fields of one mesh, in slot order ([`MeshField`]).
pub const MESH: [Param; 3] = [
    row("stiffness", Group::Mesh, "N/m", Bound::NonNegative, REQUIRED, MESHES, "mesh stiffness along the line of action"),
    row("tilt_stiffness", Group::Mesh, "N m/rad", Bound::NonNegative, ZERO, MESHES, "mesh tilt stiffness"),
    row("stiffness_center", Group::Mesh, "m", Bound::Finite, ZERO, MESHES, "axial position of the mesh stiffness centre"),
];

/// Every row of the table: gear angles, planet angle, body, bearing, mesh fields.
pub fn table() -> impl Iterator<Item = &'static Param> {
    GEAR.iter().chain(std::iter::once(&PLANET_ANGLE)).chain(BODY.iter()).chain(BEARING.iter()).chain(MESH.iter())
}

/// The top-level angles, by slot.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GearAngle {
    SunPressure,
    RingPressure,
    Helix,
}

/// The fields of a body, by slot offset.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BodyField {
    BaseRadius,
    Mass,
    TiltInertia,
    PolarInertia,
    MassCenter,
}

/// The fields of a bearing, by slot offset.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BearingField {
    AxialPosition,
    Radial,
    Axial,
    Tilt,
    Torsional,
}

/// The fields of a mesh, by slot offset.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MeshField {
    Stiffness,
    TiltStiffness,
    StiffnessCenter,
}

impl GearAngle {
    pub const ALL: [GearAngle; 3] = [GearAngle::SunPressure, GearAngle::RingPressure, GearAngle::Helix];
    pub fn param(self) -> &'static Param {
        &GEAR[self as usize]
    }
}

impl BodyField {
    pub const ALL: [BodyField; 5] = [BodyField::BaseRadius, BodyField::Mass, BodyField::TiltInertia, BodyField::PolarInertia, BodyField::MassCenter];
    pub fn param(self) -> &'static Param {
        &BODY[self as usize]
    }
}

impl BearingField {
    pub const ALL: [BearingField; 5] = [BearingField::AxialPosition, BearingField::Radial, BearingField::Axial, BearingField::Tilt, BearingField::Torsional];
    pub fn param(self) -> &'static Param {
        &BEARING[self as usize]
    }

    /// The stiffness of a bearing along or about DOF `dof` (`crate::model::PHI`..`Z`):
    /// radial for x, y; axial for z; tilt for phi, theta; torsional for beta.
    pub fn stiffness_for(dof: usize) -> BearingField {
        use crate::model::{BETA, PHI, THETA, X, Y};
        match dof {
            X | Y => BearingField::Radial,
            PHI | THETA => BearingField::Tilt,
            BETA => BearingField::Torsional,
            _ => BearingField::Axial,
        }
    }
}

impl MeshField {
    pub const ALL: [MeshField; 3] = [MeshField::Stiffness, MeshField::TiltStiffness, MeshField::StiffnessCenter];
    pub fn param(self) -> &'static Param {
        &MESH[self as usize]
    }
}

/// `base`, or `base@<planet + 1>` for planet `planet` (0-based).
pub fn path(base: &str, planet: Option<usize>) -> String {
    match planet {
        Some(i) => format!("{base}@{}", i + 1),
        None => base.to_string(),
    }
}

/// The config table of body `b` ("sun", "ring", "carrier", "planet") and, for a
/// planet, its 0-based index.
pub fn body_table(b: usize) -> (&'static str, Option<usize>) {
    match b {
        0..=2 => (BODIES[b], None),
        _ => ("planet", Some(b - 3)),
    }
}

/// Path of field `f` of body `b`: "sun.mass", "planet.mass@2".
pub fn body_path(b: usize, f: BodyField) -> String {
    let (table, planet) = body_table(b);
    path(&format!("{table}.{}", f.param().name), planet)
}

/// Path of field `f` of bearing `k` of body `b`: "ring.bearings[1].tilt", "planet.bearings[0].radial@3".
pub fn bearing_path(b: usize, k: usize, f: BearingField) -> String {
    let (table, planet) = body_table(b);
    path(&format!("{table}.bearings[{k}].{}", f.param().name), planet)
}

/// Path of field `f` of the sun-planet (`ring` false) or ring-planet mesh of planet `i` (0-based).
pub fn mesh_path(ring: bool, i: usize, f: MeshField) -> String {
    path(&format!("{}.{}", MESHES[usize::from(ring)], f.param().name), Some(i))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn enums_index_their_table_rows() {
        let names = |ps: &[Param]| ps.iter().map(|p| p.name).collect::<Vec<_>>();
        assert_eq!(GearAngle::ALL.map(|a| a.param().name).to_vec(), names(&GEAR));
        assert_eq!(BodyField::ALL.map(|f| f.param().name).to_vec(), names(&BODY));
        assert_eq!(BearingField::ALL.map(|f| f.param().name).to_vec(), names(&BEARING));
        assert_eq!(MeshField::ALL.map(|f| f.param().name).to_vec(), names(&MESH));
        for (i, f) in BodyField::ALL.iter().enumerate() {
            assert_eq!(*f as usize, i);
        }
        assert_eq!(table().count(), 3 + 1 + 5 + 5 + 3);
    }

    #[test]
    fn bounds_admit_what_they_say() {
        let helix = GearAngle::Helix.param();
        assert!(helix.admits(-1.5) && helix.admits(1.5));
        assert!(!helix.admits(std::f64::consts::FRAC_PI_2) && !helix.admits(-std::f64::consts::FRAC_PI_2));
        assert_eq!(helix.bound.rule(), "must be in (-90, 90)");
        assert_eq!(helix.to_config(std::f64::consts::FRAC_PI_2), 90.0);
        assert!(!BodyField::Mass.param().admits(0.0) && BodyField::Mass.param().admits(1e-9));
        assert!(BearingField::Radial.param().admits(0.0) && !BearingField::Radial.param().admits(-1e-300));
        assert!(!BodyField::BaseRadius.param().in_table("carrier") && BodyField::BaseRadius.param().in_table("planet"));
    }

    #[test]
    fn paths_are_the_user_syntax() {
        assert_eq!(body_path(0, BodyField::Mass), "sun.mass");
        assert_eq!(body_path(4, BodyField::PolarInertia), "planet.polar_inertia@2");
        assert_eq!(bearing_path(2, 1, BearingField::Radial), "carrier.bearings[1].radial");
        assert_eq!(bearing_path(5, 0, BearingField::Radial), "planet.bearings[0].radial@3");
        assert_eq!(mesh_path(false, 0, MeshField::Stiffness), "sun_mesh.stiffness@1");
        assert_eq!(mesh_path(true, 2, MeshField::TiltStiffness), "ring_mesh.tilt_stiffness@3");
    }
}
