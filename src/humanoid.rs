//! The canonical humanoid: every take's bodies (skeleton joints, marker groups) named as the parts of one
//! body plan, so that takes of different skeletons and marker sets compare part by part.
//!
//! The parts are the pelvis, spine, chest, neck and head, and on each side the clavicle, upper and lower
//! arm, hand, upper and lower leg, foot and toes; the pelvis's path in the world (a translation body) is
//! its own part. A skeleton body is the joint whose rotation it models, and that rotation moves the bone
//! from the joint to its child, so a joint maps to the bone it turns: CMU's `LeftHip` (the hip joint)
//! and Mixamo's `LeftUpLeg` are both the left upper leg, `LeftShoulder` is the upper arm where the
//! skeleton also has a collar joint (CMU BVH 1.1, MotionBuilder's mocapbank) and the clavicle where it
//! also has an arm joint (Mixamo, CMU's MotionBuilder skeleton).
//!
//! Names are read the way the conventions in `../shared/data` write them: a namespace before `:`
//! (`mixamorig:`, `Beta:`, `meinard:`) is dropped; words are split at `_ . - space` and at lower-to-upper
//! case changes; the side is a word (`Left`, `R`), a suffix (`Hand_L`) or a one-letter prefix on a known
//! word (`lhumerus`, `lCollar`, `LASI`, `r_thigh`). Covered: CMU (ASF, BVH 1.1, MotionBuilder), Mixamo,
//! DAZ, HDM05, ACCAD, Bandai Namco, Xia, Theia3D segments, and marker sets: Plug-in Gait (and its
//! CMU/HDM05/OptiTrack variants), Helen Hayes / Motion Analysis, Qualisys, Codamotion, Xsens, OpenSim's
//! and ART's.
//!
//! A marker body takes the part most of its markers name (ties: the earlier in the body plan). What
//! stays unmapped is listed, so a user can see it; a take with nothing mapped still joins a library, on
//! its own.
//!
//! What it leaves to others: which bodies exist (`bodies`, which names its marker groups with
//! [`marker_body_name`]), and what is compared once they are named (`library::summary`).

use std::fmt;

use serde::{Deserialize, Serialize};

/// A side of the body.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Side {
    Left,
    Right,
}

/// A part of the canonical humanoid, without its side.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Segment {
    Pelvis,
    Spine,
    Chest,
    Neck,
    Head,
    Clavicle,
    UpperArm,
    LowerArm,
    Hand,
    UpperLeg,
    LowerLeg,
    Foot,
    Toes,
    /// Where the pelvis goes in the world (a translation body).
    PelvisPath,
}

impl Segment {
    /// Whether the part comes in a left and a right.
    pub fn sided(self) -> bool {
        matches!(
            self,
            Segment::Clavicle
                | Segment::UpperArm
                | Segment::LowerArm
                | Segment::Hand
                | Segment::UpperLeg
                | Segment::LowerLeg
                | Segment::Foot
                | Segment::Toes
        )
    }

    fn word(self) -> &'static str {
        match self {
            Segment::Pelvis => "pelvis",
            Segment::Spine => "spine",
            Segment::Chest => "chest",
            Segment::Neck => "neck",
            Segment::Head => "head",
            Segment::Clavicle => "clavicle",
            Segment::UpperArm => "upper arm",
            Segment::LowerArm => "forearm",
            Segment::Hand => "hand",
            Segment::UpperLeg => "thigh",
            Segment::LowerLeg => "shin",
            Segment::Foot => "foot",
            Segment::Toes => "toes",
            Segment::PelvisPath => "pelvis path",
        }
    }

    fn key(self) -> &'static str {
        match self {
            Segment::Pelvis => "pelvis",
            Segment::Spine => "spine",
            Segment::Chest => "chest",
            Segment::Neck => "neck",
            Segment::Head => "head",
            Segment::Clavicle => "clavicle",
            Segment::UpperArm => "upper_arm",
            Segment::LowerArm => "lower_arm",
            Segment::Hand => "hand",
            Segment::UpperLeg => "upper_leg",
            Segment::LowerLeg => "lower_leg",
            Segment::Foot => "foot",
            Segment::Toes => "toes",
            Segment::PelvisPath => "pelvis_path",
        }
    }
}

/// A canonical part: a segment and, for the sided ones, its side.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Part {
    pub segment: Segment,
    pub side: Option<Side>,
}

impl Part {
    /// Every part, in body-plan order (the order of descriptors and of ties).
    pub fn all() -> Vec<Part> {
        let mut out = Vec::new();
        for s in [
            Segment::Pelvis,
            Segment::Spine,
            Segment::Chest,
            Segment::Neck,
            Segment::Head,
            Segment::Clavicle,
            Segment::UpperArm,
            Segment::LowerArm,
            Segment::Hand,
            Segment::UpperLeg,
            Segment::LowerLeg,
            Segment::Foot,
            Segment::Toes,
            Segment::PelvisPath,
        ] {
            if s.sided() {
                out.push(Part { segment: s, side: Some(Side::Left) });
                out.push(Part { segment: s, side: Some(Side::Right) });
            } else {
                out.push(Part { segment: s, side: None });
            }
        }
        out
    }

    /// Its index in [`Part::all`].
    pub fn index(self) -> usize {
        Part::all().iter().position(|&p| p == self).unwrap_or(0)
    }

    /// The key in files: `pelvis`, `upper_arm_l`, `pelvis_path`.
    pub fn key(self) -> String {
        match self.side {
            None => self.segment.key().to_string(),
            Some(Side::Left) => format!("{}_l", self.segment.key()),
            Some(Side::Right) => format!("{}_r", self.segment.key()),
        }
    }

    /// Parses [`Part::key`].
    pub fn from_key(key: &str) -> Option<Part> {
        Part::all().into_iter().find(|p| p.key() == key)
    }

    /// Words for a person: `left upper arm`, `pelvis`.
    pub fn words(self) -> String {
        match self.side {
            None => self.segment.word().to_string(),
            Some(Side::Left) => format!("left {}", self.segment.word()),
            Some(Side::Right) => format!("right {}", self.segment.word()),
        }
    }

    /// The same part on the other side (itself when unsided).
    pub fn mirror(self) -> Part {
        Part {
            segment: self.segment,
            side: self.side.map(|s| if s == Side::Left { Side::Right } else { Side::Left }),
        }
    }
}

impl fmt::Display for Part {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.key())
    }
}

/// Splits a name into lower-case words: namespace dropped, split at separators, digits and case changes
/// (`mixamorig:LeftUpLeg` → `left up leg`; `Hand_L` → `hand l`; `L.Post.Fem.` → `l post fem`).
pub fn words(name: &str) -> Vec<String> {
    let base = name.rsplit(':').next().unwrap_or(name);
    let mut out: Vec<String> = Vec::new();
    let mut cur = String::new();
    let mut prev: Option<char> = None;
    for c in base.chars() {
        let split = !c.is_alphanumeric()
            || prev.is_some_and(|p| {
                (p.is_lowercase() && c.is_uppercase())
                    || (p.is_alphabetic() && c.is_ascii_digit())
                    || (p.is_ascii_digit() && c.is_alphabetic())
            });
        if split && !cur.is_empty() {
            out.push(std::mem::take(&mut cur));
        }
        if c.is_alphanumeric() {
            cur.extend(c.to_lowercase());
        }
        prev = Some(c);
    }
    if !cur.is_empty() {
        out.push(cur);
    }
    out
}

/// Words of joint names that name no part of the body plan (fingers, face, end sites).
const DETAIL: &[&str] = &[
    "finger", "fingers", "thumb", "index", "middle", "ring", "pinky", "eye", "eyes", "jaw", "lip", "tongue",
    "brow", "cheek", "nostril", "eyelid", "end", "top", "site", "nub", "mid", "pinkie", "carpal", "hair",
];

/// What a joint name's words (side removed) say: its segment, or `Shoulder` for the word that is the
/// upper arm or the clavicle depending on the rest of the skeleton.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum JointWord {
    Part(Segment),
    Shoulder,
    /// Hip joint bones and the like: the pelvis's own bones, never animated on their own.
    Skip,
}

fn joint_segment(w: &[String], sided: bool) -> Option<JointWord> {
    use Segment::*;
    let joined: String = w.concat();
    if w.iter().any(|x| DETAIL.contains(&x.as_str())) {
        return None;
    }
    let has = |s: &str| joined.contains(s);
    let is = |s: &str| joined == s;
    Some(JointWord::Part(if has("toe") {
        Toes
    } else if has("foot") || has("ankle") {
        Foot
    } else if has("hand") || has("wrist") || has("palm") {
        Hand
    } else if has("forearm") || has("lowerarm") || has("elbow") || has("radius") || has("ulna") || is("larm")
    {
        LowerArm
    } else if has("upperarm") || has("humerus") || has("shldr") || is("arm") || is("uarm") || is("bicep") {
        UpperArm
    } else if has("collar") || has("clavicle") || has("shoulderjoint") {
        Clavicle
    } else if has("shoulder") {
        return Some(JointWord::Shoulder);
    } else if has("hipjoint") || has("buttock") {
        return Some(JointWord::Skip);
    } else if has("upleg") || has("upperleg") || has("thigh") || has("femur") || (sided && has("hip")) {
        UpperLeg
    } else if has("lowerleg")
        || has("shin")
        || has("tibia")
        || has("knee")
        || has("calf")
        || has("shank")
        || is("leg")
    {
        LowerLeg
    } else if sided {
        return None;
    } else if has("pelvis") || is("hips") || is("hip") {
        Pelvis
    } else if has("neck") {
        Neck
    } else if has("head") {
        Head
    } else if has("chest") || has("upperback") || has("thorax") || has("torso") {
        Chest
    } else if has("spine")
        || has("abdomen")
        || has("lowerback")
        || has("back")
        || has("waist")
        || has("lumbar")
    {
        Spine
    } else if is("root") || is("joint root") || joined == "jointroot" {
        return Some(JointWord::Skip);
    } else {
        return None;
    }))
}

/// Known part words that may carry a one-letter side prefix (`lhumerus`, `rthigh`, `lCollar` after
/// splitting is `l collar`, which the word test catches).
const PREFIXABLE: &[&str] = &[
    "humerus",
    "radius",
    "wrist",
    "hand",
    "femur",
    "tibia",
    "foot",
    "toes",
    "toe",
    "clavicle",
    "hipjoint",
    "shoulderjoint",
    "thigh",
    "shin",
    "shldr",
    "collar",
    "forearm",
    "buttock",
    "upperarm",
    "lowerarm",
    "upperleg",
    "lowerleg",
    "uarm",
    "larm",
    "shank",
    "hip",
    "knee",
    "ankle",
    "elbow",
    "shoulder",
    "fingers",
    "thumb",
];

/// The side a name's words give, and the words without it.
pub fn split_side(w: &[String]) -> (Option<Side>, Vec<String>) {
    let side_of = |s: &str| match s {
        "left" | "l" | "lft" => Some(Side::Left),
        "right" | "r" | "rt" | "rgt" => Some(Side::Right),
        _ => None,
    };
    if let Some(i) = w.iter().position(|x| side_of(x).is_some()) {
        let side = side_of(&w[i]);
        let rest: Vec<String> =
            w.iter().enumerate().filter(|(k, _)| *k != i).map(|(_, x)| x.clone()).collect();
        return (side, rest);
    }
    if let Some(first) = w.first() {
        for (prefix, side) in
            [("left", Side::Left), ("right", Side::Right), ("l", Side::Left), ("r", Side::Right)]
        {
            if let Some(rest) = first.strip_prefix(prefix)
                && PREFIXABLE.iter().any(|p| rest.starts_with(p))
            {
                let mut out = vec![rest.to_string()];
                out.extend(w[1..].iter().cloned());
                return (Some(side), out);
            }
        }
    }
    (None, w.to_vec())
}

/// A skeleton's joints mapped to parts: `parts[j]` for joint `j` (by its name and, for the ambiguous
/// `Shoulder`, by whether the skeleton's same side also has an arm or a collar joint).
pub fn map_joints(names: &[&str]) -> Vec<Option<Part>> {
    let read: Vec<(Option<Side>, Option<JointWord>)> = names
        .iter()
        .map(|n| {
            let (side, rest) = split_side(&words(n));
            (side, joint_segment(&rest, side.is_some()))
        })
        .collect();
    let has = |side: Option<Side>, seg: Segment| {
        read.iter().any(|(s, w)| *s == side && *w == Some(JointWord::Part(seg)))
    };
    let has_pelvis = read.iter().any(|(_, w)| *w == Some(JointWord::Part(Segment::Pelvis)));
    names
        .iter()
        .zip(&read)
        .map(|(name, (side, w))| {
            let segment = match w {
                Some(JointWord::Part(s)) => *s,
                Some(JointWord::Shoulder) => {
                    if has(*side, Segment::Clavicle) {
                        Segment::UpperArm
                    } else if has(*side, Segment::UpperArm) {
                        Segment::Clavicle
                    } else {
                        Segment::UpperArm
                    }
                }
                Some(JointWord::Skip) => {
                    // A root above the pelvis (Bandai's joint_Root) is the pelvis only when there is none.
                    let root = words(name).concat();
                    if !has_pelvis && (root == "root" || root == "jointroot") {
                        Segment::Pelvis
                    } else {
                        return None;
                    }
                }
                None => return None,
            };
            match (segment.sided(), side) {
                (true, Some(s)) => Some(Part { segment, side: Some(*s) }),
                (true, None) => None,
                (false, _) => Some(Part { segment, side: None }),
            }
        })
        .collect()
}

/// A marker's part, from its label: Plug-in Gait codes (`LASI`, `RTHI`, `C7`), their variants and the
/// words other systems write (`l_asis`, `pRightAcromion`, `R.Thigh.Upper`, `LTH1`).
pub fn marker_part(label: &str) -> Option<Part> {
    let w = words(label);
    // Xsens: a leading `p` on the point's name (pRightASI)
    let w: Vec<String> = match w.first().map(String::as_str) {
        Some("p") if w.len() > 1 => w[1..].to_vec(),
        _ => w,
    };
    let (mut side, mut rest) = split_side(&w);
    // Plug-in Gait style: one word, side letter then code (LASI, RTHI, LTH1 → "lth", "1")
    if side.is_none()
        && let Some(first) = rest.first().cloned()
        && first.len() >= 3
    {
        let (s, code) = first.split_at(1);
        let sd = match s {
            "l" => Some(Side::Left),
            "r" => Some(Side::Right),
            _ => None,
        };
        if sd.is_some() && marker_segment(code).is_some() {
            side = sd;
            rest[0] = code.to_string();
        }
    }
    let segment = rest.iter().find_map(|x| marker_segment(x)).or_else(|| marker_segment(&rest.concat()))?;
    match (segment.sided(), side) {
        (true, Some(s)) => Some(Part { segment, side: Some(s) }),
        (true, None) => None,
        (false, _) => Some(Part { segment, side: None }),
    }
}

fn marker_segment(code: &str) -> Option<Segment> {
    use Segment::*;
    let c = code;
    Some(match c {
        "asi" | "asis" | "psi" | "psis" | "sacr" | "sacrum" | "sac" | "vsac" | "pelo" | "pela" | "pell"
        | "pelp" | "pelv" | "pelvis" | "fwt" | "bwt" | "csi" | "ischialtub" | "hiporigin" | "sacral"
        | "pv" | "hip" | "ilc" => Pelvis,
        "l3" | "l5" | "llsp" | "ulsp" | "lumbar" => Spine,
        "c7" | "t10" | "t12" | "th12" | "t8" | "t4" | "clav" | "strn" | "sternum" | "rbak" | "rbac"
        | "bak" | "bac" | "px" | "ij" | "ltsp" | "utsp" | "thorax" | "torso" | "chest" | "spinalprocess" => {
            Chest
        }
        "neck" => Neck,
        "fhd" | "bhd" | "head" | "hea" | "thea" | "fhea" | "rhea" | "tophead" | "auricularis"
        | "backofhead" | "heady" | "headz" => Head,
        "sho" | "shoulder" | "acromion" | "acromium" | "clavicle" => Clavicle,
        "upa" | "uar" | "uarm" | "elb" | "elbow" | "ar" | "humerus" | "armlatepicondyle"
        | "armmedepicondyle" => UpperArm,
        "frm" | "wra" | "wrb" | "wri" | "wrist" | "fa" | "larm" | "lar" | "styloid" | "ulnarstyloid"
        | "radialstyloid" | "forearm" | "radius" => LowerArm,
        "fin" | "han" | "hand" | "hanz" | "hany" | "finger" | "fingers" => Hand,
        "thi" | "thigh" | "fem" | "femur" | "th" | "kne" | "knee" | "knjntln" | "suppat" | "lfc" | "mfc"
        | "ule" | "knj" | "feo" | "fea" | "fel" | "fep" | "antfem" | "postfem" => UpperLeg,
        "tib" | "tibia" | "shank" | "shn" | "sha" | "sk" | "ank" | "ankle" | "mal" | "mmal" | "lmal"
        | "tubtib" | "lle" | "tb" | "tio" | "tia" | "til" | "tip" | "anttib" | "posttib" | "latankle"
        | "medankle" => LowerLeg,
        "hee" | "heel" | "toe" | "to" | "mt" | "mt1" | "mt2" | "mt5" | "mth" | "foo" | "foot" | "ft"
        | "cal" | "midfoot" | "foa" | "fol" | "fop" | "too" | "toa" | "tol" | "heelcenter" | "pivotfoot" => {
            Foot
        }
        _ if c.contains("spinalprocess") => Chest,
        _ => return None,
    })
}

/// The part of a marker body: the part most of its markers name (ties: body-plan order); `None` when
/// none names one.
pub fn marker_body_part(labels: &[&str]) -> Option<Part> {
    let mut counts: Vec<(Part, usize)> = Vec::new();
    for l in labels {
        if let Some(p) = marker_part(l) {
            match counts.iter_mut().find(|c| c.0 == p) {
                Some(c) => c.1 += 1,
                None => counts.push((p, 1)),
            }
        }
    }
    counts.sort_by(|a, b| b.1.cmp(&a.1).then(a.0.index().cmp(&b.0.index())));
    counts.first().map(|c| c.0)
}

/// A readable name for a marker body: its part's words where the labels name one (`left thigh`), else its
/// markers joined by `+` (at most three, then `+N`), without a shared namespace.
pub fn marker_body_name(labels: &[&str]) -> String {
    if let Some(p) = marker_body_part(labels) {
        return p.words();
    }
    let short: Vec<&str> = labels.iter().map(|l| l.rsplit(':').next().unwrap_or(l)).collect();
    let mut name = short.iter().take(3).copied().collect::<Vec<_>>().join("+");
    if short.len() > 3 {
        name.push_str(&format!("+{}", short.len() - 3));
    }
    name
}

#[cfg(test)]
mod tests {
    use super::*;

    fn keys(names: &[&str]) -> Vec<String> {
        map_joints(names).into_iter().map(|p| p.map_or("-".to_string(), |p| p.key())).collect()
    }

    #[test]
    fn words_split_namespaces_cases_and_separators() {
        assert_eq!(words("mixamorig:LeftUpLeg"), ["left", "up", "leg"]);
        assert_eq!(words("Hand_L"), ["hand", "l"]);
        assert_eq!(words("L.Post.Fem."), ["l", "post", "fem"]);
        assert_eq!(words("LTH1"), ["lth", "1"]);
        assert_eq!(words("lCollar"), ["l", "collar"]);
    }

    #[test]
    fn cmu_conventions_map_the_bone_each_joint_turns() {
        // CMU BVH 1.1 (14_14): joints named after joints; the shoulder is the upper arm, with a collar
        assert_eq!(
            keys(&[
                "Hips",
                "LHipJoint",
                "LeftHip",
                "LeftKnee",
                "LeftAnkle",
                "LeftToe",
                "LeftCollar",
                "LeftShoulder",
                "LeftElbow",
                "LeftWrist"
            ]),
            [
                "pelvis",
                "-",
                "upper_leg_l",
                "lower_leg_l",
                "foot_l",
                "toes_l",
                "clavicle_l",
                "upper_arm_l",
                "lower_arm_l",
                "hand_l"
            ]
        );
        // CMU MotionBuilder (01_01, Xia): bones; the shoulder is the clavicle, with an arm
        assert_eq!(
            keys(&[
                "Hips",
                "LeftUpLeg",
                "LeftLeg",
                "LeftFoot",
                "LeftToeBase",
                "LeftShoulder",
                "LeftArm",
                "LeftForeArm",
                "LeftHand",
                "LThumb",
                "Spine1",
                "Neck1",
                "Head"
            ]),
            [
                "pelvis",
                "upper_leg_l",
                "lower_leg_l",
                "foot_l",
                "toes_l",
                "clavicle_l",
                "upper_arm_l",
                "lower_arm_l",
                "hand_l",
                "-",
                "spine",
                "neck",
                "head"
            ]
        );
        // ASF (CMU, HDM05, ACCAD)
        assert_eq!(
            keys(&[
                "root",
                "lhipjoint",
                "lfemur",
                "ltibia",
                "lfoot",
                "ltoes",
                "lowerback",
                "upperback",
                "thorax",
                "lowerneck",
                "head",
                "lclavicle",
                "lhumerus",
                "lradius",
                "lwrist",
                "lhand",
                "rhumerus",
                "lshoulderjoint"
            ]),
            [
                "pelvis",
                "-",
                "upper_leg_l",
                "lower_leg_l",
                "foot_l",
                "toes_l",
                "spine",
                "chest",
                "chest",
                "neck",
                "head",
                "clavicle_l",
                "upper_arm_l",
                "lower_arm_l",
                "hand_l",
                "hand_l",
                "upper_arm_r",
                "clavicle_l"
            ]
        );
    }

    #[test]
    fn mixamo_daz_bandai_and_theia_conventions() {
        assert_eq!(
            keys(&[
                "mixamorig:Hips",
                "mixamorig:Spine2",
                "mixamorig:RightShoulder",
                "mixamorig:RightArm",
                "mixamorig:HeadTop_End",
                "Beta:LeftHandThumb1"
            ]),
            ["pelvis", "spine", "clavicle_r", "upper_arm_r", "-", "-"]
        );
        assert_eq!(
            keys(&[
                "hip", "abdomen", "chest", "lCollar", "lShldr", "lForeArm", "lHand", "lButtock", "lThigh",
                "lShin", "lFoot", "rIndex1"
            ]),
            [
                "pelvis",
                "spine",
                "chest",
                "clavicle_l",
                "upper_arm_l",
                "lower_arm_l",
                "hand_l",
                "-",
                "upper_leg_l",
                "lower_leg_l",
                "foot_l",
                "-"
            ]
        );
        assert_eq!(
            keys(&[
                "joint_Root",
                "Hips",
                "Chest",
                "Shoulder_L",
                "UpperArm_L",
                "LowerArm_R",
                "UpperLeg_L",
                "LowerLeg_R",
                "Toes_L"
            ]),
            [
                "-",
                "pelvis",
                "chest",
                "clavicle_l",
                "upper_arm_l",
                "lower_arm_r",
                "upper_leg_l",
                "lower_leg_r",
                "toes_l"
            ]
        );
        assert_eq!(
            keys(&[
                "pelvis",
                "l_thigh",
                "l_shank",
                "r_foot",
                "torso",
                "l_clavicle",
                "l_uarm",
                "l_larm",
                "r_hand",
                "neck",
                "head"
            ]),
            [
                "pelvis",
                "upper_leg_l",
                "lower_leg_l",
                "foot_r",
                "chest",
                "clavicle_l",
                "upper_arm_l",
                "lower_arm_l",
                "hand_r",
                "neck",
                "head"
            ]
        );
        // a lone root is the pelvis
        assert_eq!(keys(&["joint_Root", "Spine"]), ["pelvis", "spine"]);
    }

    #[test]
    fn marker_sets_map_to_parts() {
        let k = |l: &str| marker_part(l).map_or("-".into(), |p| p.key());
        for (label, want) in [
            ("LASI", "pelvis"),
            ("Derrick:RTHI", "upper_leg_r"),
            ("A22:LTIB", "lower_leg_l"),
            ("meinard:LWRA", "lower_arm_l"),
            ("Male:RMT5", "foot_r"),
            ("C7", "chest"),
            ("LFHD", "head"),
            ("l_asis", "pelvis"),
            ("r_tubtib", "lower_leg_r"),
            ("pRightAcromion", "clavicle_r"),
            ("R.Thigh.Upper", "upper_leg_r"),
            ("L.Ant.Tib.", "lower_leg_l"),
            ("LTH1", "upper_leg_l"),
            ("RSK2", "lower_leg_r"),
            ("Human3:LUAR", "upper_arm_l"),
            ("pLeftTopOfHand", "hand_l"),
            ("pRightKneeLatEpicondyle", "upper_leg_r"),
            ("pLeftArmMedEpicondyle", "upper_arm_l"),
            ("M001", "-"),
            ("2003", "-"),
        ] {
            assert_eq!(k(label), want, "{label}");
        }
        assert_eq!(marker_body_name(&["LTHI", "LKNE", "LTIB"]), "left thigh");
        assert_eq!(marker_body_name(&["M001", "M002", "M003", "M004"]), "M001+M002+M003+1");
    }

    #[test]
    fn part_keys_round_trip_and_mirror() {
        for p in Part::all() {
            assert_eq!(Part::from_key(&p.key()), Some(p));
            assert_eq!(p.mirror().mirror(), p);
        }
        assert_eq!(Part::all().len(), 5 + 8 * 2 + 1);
    }
}
