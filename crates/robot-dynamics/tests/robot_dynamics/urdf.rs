//! URDF loading (feature `urdf`): the shipped UR5 and Panda against Pinocchio
//! (`fixtures/make_urdf_fixtures.py`), the composite-inertia merge against its
//! closed form, locking against the equivalent fixed joint, every error on a
//! small hand-written URDF, and mutated shipped files (never a panic).

use std::collections::BTreeMap;
use std::path::PathBuf;

use nalgebra::{DMatrix, Matrix3, Vector3};
use proptest::prelude::*;
use robot_dynamics::{
    ChainSpec, Coriolis, DynamicsError, Gravity, Inertia, JointLimits, LinkSpec, NoFriction,
    SerialChain, UrdfError, UrdfNote, UrdfOptions, forward_dynamics, inverse_dynamics,
};
use serde::Deserialize;

fn robots_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("robots")
}

#[derive(Deserialize)]
struct Fixtures {
    generator: String,
    robots: Vec<Robot>,
}

#[derive(Deserialize)]
struct Robot {
    name: String,
    file: String,
    locked: BTreeMap<String, f64>,
    joint_names: Vec<String>,
    states: Vec<State>,
}

#[derive(Deserialize)]
struct State {
    q: Vec<f64>,
    v: Vec<f64>,
    a: Vec<f64>,
    tau: Vec<f64>,
    #[serde(rename = "M")]
    m: Vec<Vec<f64>>,
    #[serde(rename = "C")]
    c: Vec<Vec<f64>>,
    #[serde(rename = "G")]
    g: Vec<f64>,
    qdd: Vec<f64>,
    tau_rnea: Vec<f64>,
}

fn matrix(rows: &[Vec<f64>]) -> DMatrix<f64> {
    DMatrix::from_fn(rows.len(), rows.len(), |r, c| rows[r][c])
}

/// `max |a − b| / max |b|`.
fn rel(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    let scale = b.iter().fold(f64::MIN_POSITIVE, |m, x| m.max(x.abs()));
    a.iter()
        .zip(b)
        .fold(0.0, |m: f64, (x, y)| m.max((x - y).abs()))
        / scale
}

fn options(locked: &BTreeMap<String, f64>) -> UrdfOptions {
    UrdfOptions {
        locked: locked.clone(),
        ..UrdfOptions::default()
    }
}

#[test]
fn shipped_arms_match_pinocchio() {
    let f: Fixtures =
        serde_json::from_str(include_str!("../../fixtures/pinocchio_urdf.json")).unwrap();
    assert!(f.generator.starts_with("pinocchio"));
    let names: Vec<&str> = f.robots.iter().map(|r| r.name.as_str()).collect();
    assert_eq!(names, ["ur5", "panda", "ur5_wrist2_locked"]);
    for robot in &f.robots {
        let arm =
            SerialChain::from_urdf_file(robots_dir().join(&robot.file), &options(&robot.locked))
                .unwrap();
        assert_eq!(arm.joint_names, robot.joint_names, "{}", robot.name);
        let chain = &arm.chain;
        assert!(robot.states.len() >= if robot.locked.is_empty() { 50 } else { 20 });
        let mut worst: f64 = 0.0;
        for (k, s) in robot.states.iter().enumerate() {
            let what = format!("{} state {k}", robot.name);
            let m = chain.inertia(&s.q).unwrap();
            let m_ref = matrix(&s.m);
            let c = chain.coriolis(&s.q, &s.v).unwrap();
            let c_ref = matrix(&s.c);
            let g = chain.gravity(&s.q).unwrap();
            let qdd = forward_dynamics(chain, &NoFriction, &s.q, &s.v, &s.tau, None).unwrap();
            let tau = inverse_dynamics(chain, &NoFriction, &s.q, &s.v, &s.a).unwrap();
            let errors = [
                ("M", rel(m.as_slice(), m_ref.as_slice())),
                ("C", rel(c.as_slice(), c_ref.as_slice())),
                ("G", rel(&g, &s.g)),
                ("qdd (aba)", rel(&qdd, &s.qdd)),
                ("tau (rnea)", rel(&tau, &s.tau_rnea)),
            ];
            for (name, e) in errors {
                assert!(e <= 1e-10, "{what}: {name} relative error {e:e}");
                worst = worst.max(e);
            }
        }
        eprintln!(
            "{}: max relative error against Pinocchio {worst:.1e}",
            robot.name
        );
    }
}

#[test]
// The UR5 file writes 2π as 6.28318530718; the limits are that literal.
#[allow(clippy::approx_constant)]
fn shipped_arms_load_with_default_options() {
    let ur5 = SerialChain::from_urdf_file(robots_dir().join("ur5.urdf"), &UrdfOptions::default())
        .unwrap();
    assert_eq!(ur5.robot, "ur5");
    assert_eq!(
        (ur5.base.as_str(), ur5.tip.as_str()),
        ("world", "wrist_3_link")
    );
    assert_eq!(
        ur5.joint_names,
        [
            "shoulder_pan_joint",
            "shoulder_lift_joint",
            "elbow_joint",
            "wrist_1_joint",
            "wrist_2_joint",
            "wrist_3_joint"
        ]
    );
    assert_eq!(
        ur5.limits[0],
        JointLimits {
            lower: Some(-6.28318530718),
            upper: Some(6.28318530718),
            velocity: Some(3.15),
            effort: Some(150.0),
            damping: Some(0.0),
            friction: Some(0.0),
        }
    );
    // base_link and its `base` frame are fixed to the world; ee_link and
    // tool0 are merged into wrist_3_link.
    for (link, into) in [
        ("base_link", "world"),
        ("base", "world"),
        ("ee_link", "wrist_3_link"),
        ("tool0", "wrist_3_link"),
    ] {
        let note = UrdfNote::Merged {
            link: link.into(),
            into: into.into(),
        };
        assert!(
            ur5.notes.contains(&note),
            "{note} missing from {:?}",
            ur5.notes
        );
    }
    let panda =
        SerialChain::from_urdf_file(robots_dir().join("panda.urdf"), &UrdfOptions::default())
            .unwrap();
    assert_eq!(panda.joint_names.len(), 7);
    assert_eq!(panda.tip, "panda_link7");
    assert_eq!(panda.limits[3].upper, Some(-0.0698));
    assert_eq!(panda.limits[0].damping, Some(0.003));
    // The hand (0.73 kg) is part of the last body.
    let last: &LinkSpec = panda.chain.spec().links.last().unwrap();
    assert!((last.mass - (0.735522 + 0.73)).abs() < 1e-12);
}

/// A two-link URDF: `upper` moved by a revolute joint, `tool` fixed to it
/// with a rotated placement, `finger` on a prismatic side branch.
fn arm_urdf(tool_joint: &str, finger_joint: &str) -> String {
    let finger_link = if finger_joint.is_empty() {
        ""
    } else {
        FINGER_LINK
    };
    format!(
        r#"<robot name="arm">
  <link name="base"/>
  <link name="upper">
    <inertial><origin xyz="0.2 0.01 -0.03" rpy="0.1 0.2 0.3"/><mass value="1.5"/>
      <inertia ixx="0.01" ixy="0.001" ixz="0" iyy="0.02" iyz="0.002" izz="0.025"/></inertial>
  </link>
  <link name="tool">
    <inertial><origin xyz="0.05 0 0.02" rpy="0 0.4 0"/><mass value="0.4"/>
      <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.003" iyz="0" izz="0.004"/></inertial>
  </link>
  {finger_link}
  <joint name="shoulder" type="revolute">
    <parent link="base"/><child link="upper"/><origin xyz="0 0 0.1"/><axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" effort="50" velocity="3"/>
  </joint>
  {tool_joint}
  {finger_joint}
</robot>"#
    )
}

const FINGER_LINK: &str = r#"<link name="finger">
    <inertial><origin xyz="0 0.01 0"/><mass value="0.1"/>
      <inertia ixx="1e-5" ixy="0" ixz="0" iyy="2e-5" iyz="0" izz="2e-5"/></inertial>
  </link>"#;
const TOOL_FIXED: &str = r#"<joint name="flange" type="fixed">
    <parent link="upper"/><child link="tool"/><origin xyz="0.5 0 0" rpy="0.3 -0.2 1.0"/>
  </joint>"#;
const FINGER_PRISMATIC: &str = r#"<joint name="finger_joint" type="prismatic">
    <parent link="tool"/><child link="finger"/><origin xyz="0 0 0.05"/><axis xyz="0 1 0"/>
    <limit lower="0" upper="0.04" effort="10" velocity="0.2"/>
  </joint>"#;

fn rpy(r: f64, p: f64, y: f64) -> Matrix3<f64> {
    *nalgebra::Rotation3::from_euler_angles(r, p, y).matrix()
}

/// `(mass, com, inertia about com)` of a URDF `<inertial>` in the link frame.
fn part(
    m: f64,
    xyz: [f64; 3],
    r: Matrix3<f64>,
    diag: Matrix3<f64>,
) -> (f64, Vector3<f64>, Matrix3<f64>) {
    (m, Vector3::from(xyz), r * diag * r.transpose())
}

#[test]
fn fixed_link_merge_matches_the_closed_form() {
    let arm =
        SerialChain::from_urdf_str(&arm_urdf(TOOL_FIXED, ""), &UrdfOptions::default()).unwrap();
    assert_eq!(arm.joint_names, ["shoulder"]);
    // Closed form: the tool's centre of mass and tensor placed in the upper
    // arm's frame, then m = m₁ + m₂, c = (m₁c₁ + m₂c₂)/m and the parallel-axis
    // theorem I = Σ I_k + m_k (|d_k|² 1 − d_k d_kᵀ), d_k = c_k − c.
    let i_upper = Matrix3::new(0.01, 0.001, 0.0, 0.001, 0.02, 0.002, 0.0, 0.002, 0.025);
    let (m1, c1, i1) = part(1.5, [0.2, 0.01, -0.03], rpy(0.1, 0.2, 0.3), i_upper);
    let flange_r = rpy(0.3, -0.2, 1.0);
    let flange_p = Vector3::new(0.5, 0.0, 0.0);
    let (m2, c2_tool, i2_tool) = part(
        0.4,
        [0.05, 0.0, 0.02],
        rpy(0.0, 0.4, 0.0),
        Matrix3::from_diagonal(&Vector3::new(0.002, 0.003, 0.004)),
    );
    let c2 = flange_r * c2_tool + flange_p;
    let i2 = flange_r * i2_tool * flange_r.transpose();
    let m = m1 + m2;
    let c = (c1 * m1 + c2 * m2) / m;
    let pa = |d: Vector3<f64>| Matrix3::identity() * d.norm_squared() - d * d.transpose();
    let i = i1 + i2 + pa(c1 - c) * m1 + pa(c2 - c) * m2;
    let link = &arm.chain.spec().links[0];
    assert!((link.mass - m).abs() < 1e-15);
    for a in 0..3 {
        assert!(
            (link.com[a] - c[a]).abs() < 1e-15,
            "com {:?} vs {c}",
            link.com
        );
        for b in 0..3 {
            assert!(
                (link.inertia[a][b] - i[(a, b)]).abs() < 1e-15,
                "inertia {:?} vs {i}",
                link.inertia
            );
        }
    }
    assert_eq!(
        arm.notes,
        [UrdfNote::Merged {
            link: "tool".into(),
            into: "upper".into()
        }]
    );
}

#[test]
fn a_locked_side_joint_is_the_fixed_joint_at_that_position() {
    let locked = BTreeMap::from([("finger_joint".to_owned(), 0.03)]);
    let opts = UrdfOptions {
        locked,
        tip: Some("upper".into()),
        ..UrdfOptions::default()
    };
    let a = SerialChain::from_urdf_str(&arm_urdf(TOOL_FIXED, FINGER_PRISMATIC), &opts).unwrap();
    let finger_fixed = r#"<joint name="finger_joint" type="fixed">
    <parent link="tool"/><child link="finger"/><origin xyz="0 0.03 0.05"/>
  </joint>"#;
    let b =
        SerialChain::from_urdf_str(&arm_urdf(TOOL_FIXED, finger_fixed), &UrdfOptions::default())
            .unwrap();
    let (la, lb) = (&a.chain.spec().links[0], &b.chain.spec().links[0]);
    assert!((la.mass - lb.mass).abs() < 1e-15);
    for r in 0..3 {
        assert!((la.com[r] - lb.com[r]).abs() < 1e-15);
        for c in 0..3 {
            assert!((la.inertia[r][c] - lb.inertia[r][c]).abs() < 1e-15);
        }
    }
    assert!(a.notes.contains(&UrdfNote::Locked {
        joint: "finger_joint".into(),
        position: 0.03
    }));
    // By default the single leaf `finger` is the tip: the prismatic joint
    // is then a chain joint, behind the fixed flange.
    let d = SerialChain::from_urdf_str(
        &arm_urdf(TOOL_FIXED, FINGER_PRISMATIC),
        &UrdfOptions::default(),
    )
    .unwrap();
    assert_eq!(d.tip, "finger");
    assert_eq!(d.joint_names, ["shoulder", "finger_joint"]);
}

#[test]
fn a_locked_path_joint_composes_into_the_next_origin() {
    // Locking the shoulder of a two-joint chain at 0.4 rad leaves one joint
    // whose origin is the shoulder's placement rotated by 0.4 about y.
    let urdf = r#"<robot name="two">
  <link name="base"/>
  <link name="a"><inertial><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
  <link name="b"><inertial><origin xyz="0.3 0 0"/><mass value="2"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.02"/></inertial></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="a"/><origin xyz="0 0 0.2"/><axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="j2" type="continuous"><parent link="a"/><child link="b"/><origin xyz="0.5 0 0"/><axis xyz="0 0 1"/></joint>
</robot>"#;
    let opts = UrdfOptions {
        locked: BTreeMap::from([("j1".to_owned(), 0.4)]),
        ..UrdfOptions::default()
    };
    let arm = SerialChain::from_urdf_str(urdf, &opts).unwrap();
    assert_eq!(arm.joint_names, ["j2"]);
    assert_eq!(arm.limits[0], JointLimits::default()); // continuous, no <limit>, no <dynamics>
    let o = arm.chain.spec().joints[0].origin;
    let r = rpy(0.0, 0.4, 0.0);
    let p = Vector3::new(0.0, 0.0, 0.2) + r * Vector3::new(0.5, 0.0, 0.0);
    let r_back = rpy(o.rpy[0], o.rpy[1], o.rpy[2]);
    assert!((r_back - r).amax() < 1e-15 && (Vector3::from(o.xyz) - p).amax() < 1e-15);
    // Link a is fixed to the base once j1 is locked: only b moves.
    assert!((arm.chain.spec().links[0].mass - 2.0).abs() < 1e-15);
}

#[test]
fn zero_mass_links_and_round_off_inertia_are_accepted() {
    // A massless link between two joints, and exported round-off
    // (ixx = −5.4e−20 kg·m² on a 1 kg link) pass.
    let spec = |ixx: f64, mass0: f64| ChainSpec {
        joints: serde_json::from_str(
            r#"[{"kind": "revolute", "axis": [0, 0, 1]},
                {"kind": "revolute", "origin": {"xyz": [0.5, 0, 0]}, "axis": [0, 1, 0]}]"#,
        )
        .unwrap(),
        links: vec![
            LinkSpec {
                mass: mass0,
                com: [0.0; 3],
                inertia: [[0.0; 3]; 3],
            },
            LinkSpec {
                mass: 1.0,
                com: [0.2, 0.0, 0.0],
                inertia: [[ixx, 0.0, 0.0], [0.0, 0.01, 0.0], [0.0, 0.0, 0.01]],
            },
        ],
        gravity: [0.0, 0.0, -9.81],
    };
    assert!(SerialChain::new(spec(-5.4e-20, 0.0)).is_ok());
    // Genuinely negative, or a massless tail, is still rejected.
    let err = SerialChain::new(spec(-1e-6, 1.0)).unwrap_err();
    assert!(
        matches!(&err, DynamicsError::InvalidParameter { name, .. } if name == "links[1].inertia"),
        "{err}"
    );
    let mut s = spec(0.0, 1.0);
    s.links[1].mass = 0.0;
    s.links[1].inertia = [[0.0; 3]; 3];
    let err = SerialChain::new(s).unwrap_err();
    assert!(
        matches!(&err, DynamicsError::InvalidParameter { name, .. } if name == "links[1].mass"),
        "{err}"
    );
}

/// A one-joint robot whose parts the error tests replace.
fn small(links: &str, joints: &str) -> String {
    format!("<robot name=\"small\">{links}{joints}</robot>")
}
const L_BASE: &str = r#"<link name="base"/>"#;
const L_ARM: &str = r#"<link name="arm"><inertial><origin xyz="0.1 0 0"/><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>"#;
const J_ARM: &str = r#"<joint name="j" type="revolute"><parent link="base"/><child link="arm"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>"#;

fn load(xml: &str) -> Result<robot_dynamics::UrdfChain, UrdfError> {
    SerialChain::from_urdf_str(xml, &UrdfOptions::default())
}

fn with(xml: &str, opts: UrdfOptions) -> Result<robot_dynamics::UrdfChain, UrdfError> {
    SerialChain::from_urdf_str(xml, &opts)
}

#[test]
fn every_error_names_what_is_wrong() {
    let ok = small(&format!("{L_BASE}{L_ARM}"), J_ARM);
    assert!(load(&ok).is_ok());
    let links = format!("{L_BASE}{L_ARM}");

    // Missing file: the file is named.
    let missing = robots_dir().join("no-such-robot.urdf");
    let e = SerialChain::from_urdf_file(&missing, &UrdfOptions::default()).unwrap_err();
    assert!(
        matches!(&e, UrdfError::Read { file: Some(f), .. } if *f == missing),
        "{e}"
    );
    assert!(e.to_string().contains("no-such-robot.urdf"), "{e}");

    // Malformed and truncated XML.
    assert!(matches!(
        load("<robot name=\"x\"><link name=\"a\"></robot>"),
        Err(UrdfError::Parse { .. })
    ));
    assert!(matches!(
        load(&ok[..ok.len() / 2]),
        Err(UrdfError::Parse { .. })
    ));
    assert!(matches!(load(""), Err(UrdfError::Parse { .. })));
    // A number that does not parse.
    let bad = ok.replace(r#"<mass value="1"/>"#, r#"<mass value="one"/>"#);
    assert!(matches!(load(&bad), Err(UrdfError::Parse { .. })));

    assert!(matches!(
        load("<robot name=\"x\"/>"),
        Err(UrdfError::NoLinks { .. })
    ));
    let e = load(&small(&format!("{L_BASE}{L_ARM}{L_BASE}"), J_ARM)).unwrap_err();
    assert!(
        matches!(&e, UrdfError::DuplicateName { element: "link", name, .. } if name == "base"),
        "{e}"
    );
    let e = load(&small(&links, &format!("{J_ARM}{J_ARM}"))).unwrap_err();
    assert!(
        matches!(&e, UrdfError::DuplicateName { element: "joint", name, .. } if name == "j"),
        "{e}"
    );

    // Unknown links: named by a joint, by the options.
    let e = load(&small(&links, &J_ARM.replace("\"base\"", "\"basis\""))).unwrap_err();
    assert!(
        matches!(&e, UrdfError::UnknownLink { link, element, .. } if link == "basis" && element == "joint `j` parent"),
        "{e}"
    );
    let e = with(
        &ok,
        UrdfOptions {
            base: Some("nope".into()),
            ..Default::default()
        },
    )
    .unwrap_err();
    assert!(
        matches!(&e, UrdfError::UnknownLink { element, .. } if element == "options.base"),
        "{e}"
    );
    let e = with(
        &ok,
        UrdfOptions {
            tip: Some("nope".into()),
            ..Default::default()
        },
    )
    .unwrap_err();
    assert!(
        matches!(&e, UrdfError::UnknownLink { element, .. } if element == "options.tip"),
        "{e}"
    );
    let e = with(
        &ok,
        UrdfOptions {
            locked: BTreeMap::from([("k".to_owned(), 0.0)]),
            ..Default::default()
        },
    )
    .unwrap_err();
    assert!(
        matches!(&e, UrdfError::UnknownJoint { joint, .. } if joint == "k"),
        "{e}"
    );

    // Not a tree: two parents, a loop.
    let j2 = J_ARM.replace("name=\"j\"", "name=\"j2\"");
    let l_other = r#"<link name="other"/>"#;
    let e = load(&small(
        &format!("{links}{l_other}"),
        &format!("{J_ARM}{}", j2.replace("\"base\"", "\"other\"")),
    ))
    .unwrap_err();
    assert!(
        matches!(&e, UrdfError::MultipleParents { link, joints, .. } if link == "arm" && joints == &["j", "j2"]),
        "{e}"
    );
    let back =
        r#"<joint name="back" type="fixed"><parent link="arm"/><child link="base"/></joint>"#;
    let e = load(&small(&links, &format!("{J_ARM}{back}"))).unwrap_err();
    assert!(matches!(e, UrdfError::Loop { .. }), "{e}");
    let selfloop =
        r#"<joint name="s" type="fixed"><parent link="arm"/><child link="arm"/></joint>"#;
    assert!(matches!(
        load(&small(&links, selfloop)),
        Err(UrdfError::Loop { .. })
    ));

    // Several roots; several branches; tip above base; nothing moves.
    let e = load(&small(&format!("{links}{l_other}"), J_ARM)).unwrap_err();
    assert!(
        matches!(&e, UrdfError::MultipleRoots { roots, .. } if roots == &["base", "other"]),
        "{e}"
    );
    let l_arm2 = L_ARM.replace("\"arm\"", "\"arm2\"");
    let j_arm2 = J_ARM
        .replace("name=\"j\"", "name=\"j2\"")
        .replace("\"arm\"", "\"arm2\"");
    let two = small(&format!("{links}{l_arm2}"), &format!("{J_ARM}{j_arm2}"));
    let e = load(&two).unwrap_err();
    assert!(
        matches!(&e, UrdfError::AmbiguousTip { leaves, .. } if leaves == &["arm", "arm2"]),
        "{e}"
    );
    let b = with(
        &two,
        UrdfOptions {
            tip: Some("arm2".into()),
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(b.joint_names, ["j2"]);
    assert!(b.notes.contains(&UrdfNote::Locked {
        joint: "j".into(),
        position: 0.0
    }));
    let e = with(
        &ok,
        UrdfOptions {
            base: Some("arm".into()),
            tip: Some("base".into()),
            ..Default::default()
        },
    )
    .unwrap_err();
    assert!(
        matches!(&e, UrdfError::TipNotBelowBase { base, tip, .. } if base == "arm" && tip == "base"),
        "{e}"
    );
    let fixed = J_ARM.replace("revolute", "fixed");
    let e = load(&small(&links, &fixed)).unwrap_err();
    assert!(matches!(e, UrdfError::NoMovingJoint { .. }), "{e}");
    let e = with(
        &ok,
        UrdfOptions {
            tip: Some("base".into()),
            ..Default::default()
        },
    )
    .unwrap_err();
    assert!(matches!(e, UrdfError::NoMovingJoint { .. }), "{e}");

    // Unsupported joints on the path.
    for t in ["floating", "planar"] {
        let e = load(&small(&links, &J_ARM.replace("revolute", t))).unwrap_err();
        assert!(
            matches!(&e, UrdfError::UnsupportedJoint { joint, joint_type, .. } if joint == "j" && joint_type == t),
            "{e}"
        );
    }
    let mimic = J_ARM.replace("</joint>", r#"<mimic joint="j0"/></joint>"#);
    let e = load(&small(&links, &mimic)).unwrap_err();
    assert!(
        matches!(&e, UrdfError::UnsupportedJoint { reason, .. } if reason.contains("mimic")),
        "{e}"
    );
    let e = with(
        &small(&links, &fixed),
        UrdfOptions {
            locked: BTreeMap::from([("j".to_owned(), 0.1)]),
            ..Default::default()
        },
    )
    .unwrap_err();
    assert!(matches!(e, UrdfError::UnsupportedJoint { .. }), "{e}");

    // NaN, infinities and out-of-range numbers, each named.
    for (from, to, element, attribute) in [
        (
            r#"<mass value="1"/>"#,
            r#"<mass value="NaN"/>"#,
            "link `arm`",
            "inertial mass",
        ),
        (
            r#"<mass value="1"/>"#,
            r#"<mass value="-1"/>"#,
            "link `arm`",
            "inertial mass",
        ),
        (
            r#"<mass value="1"/>"#,
            r#"<mass value="inf"/>"#,
            "link `arm`",
            "inertial mass",
        ),
        (
            r#"xyz="0.1 0 0""#,
            r#"xyz="0.1 nan 0""#,
            "link `arm`",
            "inertial origin xyz",
        ),
        (
            r#"izz="0.01""#,
            r#"izz="-inf""#,
            "link `arm`",
            "inertial inertia",
        ),
        (
            r#"<axis xyz="0 0 1"/>"#,
            r#"<axis xyz="0 0 0"/>"#,
            "joint `j`",
            "axis xyz",
        ),
        (
            r#"<axis xyz="0 0 1"/>"#,
            r#"<axis xyz="0 0 NaN"/>"#,
            "joint `j`",
            "axis xyz",
        ),
        (
            r#"velocity="1""#,
            r#"velocity="-1""#,
            "joint `j`",
            "limit velocity",
        ),
        (r#"lower="-1""#, r#"lower="2""#, "joint `j`", "limit lower"),
        (r#"upper="1""#, r#"upper="NaN""#, "joint `j`", "limit upper"),
    ] {
        let xml = ok.replace(from, to);
        assert_ne!(xml, ok, "{from}");
        let e = load(&xml).unwrap_err();
        assert!(
            matches!(&e, UrdfError::InvalidAttribute { element: el, attribute: at, .. } if el == element && at == attribute),
            "{to}: {e}"
        );
    }
    let e = with(
        &ok,
        UrdfOptions {
            gravity: [0.0, f64::NAN, 0.0],
            ..Default::default()
        },
    )
    .unwrap_err();
    assert!(
        matches!(&e, UrdfError::InvalidOption { option, .. } if option == "gravity"),
        "{e}"
    );
    let e = with(
        &ok,
        UrdfOptions {
            locked: BTreeMap::from([("j".to_owned(), f64::INFINITY)]),
            ..Default::default()
        },
    )
    .unwrap_err();
    assert!(
        matches!(&e, UrdfError::InvalidOption { option, .. } if option == "locked[`j`]"),
        "{e}"
    );

    // Non-physical inertia: rejected, or projected with a note.
    let bad = ok.replace(r#"izz="0.01""#, r#"izz="0.05""#); // 0.01 + 0.01 < 0.05
    let e = load(&bad).unwrap_err();
    assert!(
        matches!(&e, UrdfError::NonPhysicalInertia { link, reason, .. } if link == "arm" && reason.contains("triangle")),
        "{e}"
    );
    let bad_neg = ok.replace(r#"ixx="0.01""#, r#"ixx="-0.01""#);
    let e = load(&bad_neg).unwrap_err();
    assert!(
        matches!(&e, UrdfError::NonPhysicalInertia { reason, .. } if reason.contains("semi-definite")),
        "{e}"
    );
    for xml in [&bad, &bad_neg] {
        let p = with(
            xml,
            UrdfOptions {
                project_inertia: true,
                ..Default::default()
            },
        )
        .unwrap();
        assert!(
            matches!(&p.notes[..], [UrdfNote::ProjectedInertia { link, change }] if link == "arm" && *change > 1e-3),
            "{:?}",
            p.notes
        );
    }

    // A massless moving link.
    let massless = ok
        .replace(r#"<mass value="1"/>"#, r#"<mass value="0"/>"#)
        .replace("0.01\"", "0\"");
    let e = load(&massless).unwrap_err();
    assert!(
        matches!(&e, UrdfError::MasslessSubchain { joint, .. } if joint == "j"),
        "{e}"
    );

    // The chain's own checks, wrapped: a composite so far out that its
    // parallel-axis term overflows.
    let tool = r#"<link name="tool"><inertial><mass value="1e300"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial></link>"#;
    let flange = r#"<joint name="f" type="fixed"><parent link="arm"/><child link="tool"/><origin xyz="1e10 0 0"/></joint>"#;
    let e = load(&small(
        &format!("{links}{tool}"),
        &format!("{J_ARM}{flange}"),
    ))
    .unwrap_err();
    assert!(
        matches!(
            &e,
            UrdfError::Chain {
                source: DynamicsError::InvalidParameter { .. },
                ..
            }
        ),
        "{e}"
    );

    // Errors from a file name it.
    let dir = std::env::temp_dir().join(format!("robot-dynamics-urdf-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("bad.urdf");
    std::fs::write(&path, &bad).unwrap();
    let e = SerialChain::from_urdf_file(&path, &UrdfOptions::default()).unwrap_err();
    assert_eq!(e.file(), Some(path.as_path()));
    assert!(
        e.to_string().starts_with(&path.display().to_string()),
        "{e}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Byte offsets of the start tags (`<name`, not `</`, `<?`, `<!`) of `xml`.
fn start_tags(xml: &str) -> Vec<usize> {
    xml.match_indices('<')
        .map(|(i, _)| i)
        .filter(|&i| xml[i + 1..].starts_with(|c: char| c.is_ascii_alphabetic()))
        .collect()
}

/// `xml` without the element starting at `start`.
fn delete_element(xml: &str, start: usize) -> String {
    let open_end = start + xml[start..].find('>').unwrap();
    let end = if xml[..open_end].ends_with('/') {
        open_end + 1
    } else {
        let name: String = xml[start + 1..]
            .chars()
            .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
            .collect();
        let close = format!("</{name}>");
        xml[open_end..]
            .find(&close)
            .map_or(xml.len(), |i| open_end + i + close.len())
    };
    format!("{}{}", &xml[..start], &xml[end..])
}

/// Byte ranges of the numbers inside attribute values of `xml`.
fn numbers(xml: &str) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut in_value = false;
    let mut start = None;
    for (i, c) in xml.char_indices() {
        if c == '"' {
            in_value = !in_value;
        }
        let numeric = in_value && (c.is_ascii_digit() || matches!(c, '.' | '-' | '+' | 'e' | 'E'));
        match (numeric, start) {
            (true, None) => start = Some(i),
            (false, Some(s)) => {
                if xml[s..i].parse::<f64>().is_ok() {
                    out.push((s, i));
                }
                start = None;
            }
            _ => {}
        }
    }
    out
}

/// Loads a mutated text; a chain that loads must evaluate without panicking.
fn load_never_panics(xml: &str) {
    if let Ok(arm) = load(xml) {
        let n = arm.joint_names.len();
        let q = vec![0.1; n];
        let _ = arm.chain.inertia(&q);
        let _ = arm.chain.gravity(&q);
        let _ = forward_dynamics(&arm.chain, &NoFriction, &q, &q, &q, None);
    }
}

fn shipped() -> [String; 2] {
    ["ur5.urdf", "panda.urdf"].map(|f| std::fs::read_to_string(robots_dir().join(f)).unwrap())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(96))]

    #[test]
    fn deleting_an_element_never_panics(which in 0..2usize, pick in any::<prop::sample::Index>()) {
        let xml = &shipped()[which];
        let tags = start_tags(xml);
        load_never_panics(&delete_element(xml, tags[pick.index(tags.len())]));
    }

    #[test]
    fn a_bad_number_never_panics(
        which in 0..2usize,
        pick in any::<prop::sample::Index>(),
        value in prop::sample::select(vec!["NaN", "-1", "-0.5", "1e300", "-1e300", "inf", "-inf", "0", "1e-300"]),
    ) {
        let xml = &shipped()[which];
        let spots = numbers(xml);
        let (s, e) = spots[pick.index(spots.len())];
        load_never_panics(&format!("{}{value}{}", &xml[..s], &xml[e..]));
    }

    #[test]
    fn truncating_never_panics(which in 0..2usize, pick in any::<prop::sample::Index>()) {
        let xml = &shipped()[which];
        let mut cut = pick.index(xml.len());
        while !xml.is_char_boundary(cut) {
            cut -= 1;
        }
        let r = load(&xml[..cut]);
        prop_assert!(r.is_err() || cut > xml.len() - 12, "truncated at {cut} loaded");
    }
}
