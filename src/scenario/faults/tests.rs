//! Tests of [`super`].

use crate::fault::FaultKind;
use crate::scenario::{ScenarioError, from_toml_str, from_toml_with_overrides};

fn faults(toml: &str) -> Result<Vec<crate::fault::Fault>, ScenarioError> {
    from_toml_str(toml, "t").map(|s| s.faults)
}

fn field_error(toml: &str) -> (String, String) {
    match faults(toml) {
        Err(ScenarioError::Field { path, problem, .. }) => (path, problem),
        other => panic!("expected a field error, got {other:?}"),
    }
}

#[test]
fn a_blackout_of_one_link_and_an_endless_wind_for_all() {
    let f = faults(
        "[[faults]]\nkind = \"blackout\"\nuav = \"uav2\"\nat_s = 10\nduration_s = 2\n\
         [[faults]]\nkind = \"wind\"\nvelocity = [3, 0, 0]\n",
    )
    .expect("valid");
    assert_eq!(f[0].kind, FaultKind::Blackout { link: Some(1) });
    assert_eq!((f[0].window.start_s, f[0].window.end_s), (10.0, 12.0));
    match &f[1].kind {
        FaultKind::Wind { uav: None, wind } => {
            // 3 m/s east is +y in NED.
            assert_eq!(wind.steady_ned_m_s, crate::DVec3::new(0.0, 3.0, 0.0));
            assert_eq!(wind.drag_kg_m, 0.005);
        }
        other => panic!("{other:?}"),
    }
    assert!(f[1].window.end_s.is_infinite());
}

#[test]
fn bad_faults_name_their_field() {
    let cases = [
        ("kind = \"meteor\"", "faults[0].kind", "unknown fault kind"),
        (
            "kind = \"wind\"\nfraction = 0.5",
            "faults[0].fraction",
            "takes no",
        ),
        (
            "kind = \"thrust-loss\"\nfraction = 0.5",
            "faults[0].uav",
            "needs the UAV",
        ),
        (
            "kind = \"thrust-loss\"\nuav = \"uav1\"\nfraction = 1.5",
            "faults[0].fraction",
            "(0, 1]",
        ),
        (
            "kind = \"blackout\"\nuav = \"uav9\"",
            "faults[0].uav",
            "no UAV is named",
        ),
        (
            "kind = \"blackout\"\nduration_s = 0",
            "faults[0].duration_s",
            "> 0",
        ),
        ("kind = \"loss\"", "faults[0].probability", "required"),
        (
            "kind = \"loss\"\nmodel = \"gilbert-elliott\"\np_good_to_bad = 0.1",
            "faults[0].p_bad_to_good",
            "required",
        ),
        (
            "kind = \"reorder\"\nprobability = 0.1",
            "faults[0].extra_delay_s",
            "> 0",
        ),
        (
            "kind = \"gripper\"\nuav = \"uav1\"",
            "faults[0].fails",
            "required",
        ),
        (
            "kind = \"latency\"\nlatency_s = -1",
            "faults[0].latency_s",
            ">= 0",
        ),
        ("kind = \"crash\"", "faults[0].actor", "required"),
        (
            "kind = \"crash\"\nactor = \"estimator\"",
            "faults[0].uav",
            "needs the UAV",
        ),
        (
            "kind = \"crash\"\nactor = \"gripper\"",
            "faults[0].actor",
            "cannot crash",
        ),
        (
            "kind = \"crash\"\nactor = \"planner\"\nuav = \"uav1\"",
            "faults[0].uav",
            "the planner is on the ground",
        ),
        ("kind = \"hang\"", "faults[0].actor", "required"),
        (
            "kind = \"hang\"\nactor = \"estimator\"",
            "faults[0].uav",
            "an estimator hang needs the UAV",
        ),
        (
            "kind = \"hang\"\nactor = \"flight-software\"",
            "faults[0].actor",
            "cannot hang",
        ),
        (
            "kind = \"crash\"\nactor = \"uav\"",
            "faults[0].uav",
            "mission software crash needs the UAV",
        ),
        (
            "kind = \"hang\"\nactor = \"uav\"\nuav = \"uav1\"",
            "faults[0].actor",
            "cannot hang here",
        ),
        (
            "kind = \"crash\"\nactor = \"estimator\"\nuav = \"uav1\"\nreboot_s = 2",
            "faults[0].reboot_s",
            "only a UAV's mission software",
        ),
        (
            "kind = \"crash\"\nactor = \"uav\"\nuav = \"uav1\"\nrestart = false\nreboot_s = 2",
            "faults[0].reboot_s",
            "not restarted does not reboot",
        ),
        (
            "kind = \"crash\"\nactor = \"uav\"\nuav = \"uav1\"\nreboot_s = 0",
            "faults[0].reboot_s",
            "must be > 0",
        ),
        (
            "kind = \"crash\"\nactor = \"uav\"\nuav = \"uav1\"\nreboot_s = 1000",
            "faults[0].reboot_s",
            "out of range",
        ),
        (
            "kind = \"crash\"\nactor = \"coordinator\"\nduration_s = 1",
            "faults[0].duration_s",
            "happens at at_s",
        ),
        (
            "kind = \"latency\"\nlatency_s = 600",
            "faults[0].latency_s",
            "out of range",
        ),
        (
            "kind = \"wind\"\nvelocity = [0, 1000, 0]",
            "faults[0].velocity",
            "out of range",
        ),
    ];
    for (body, path, problem) in cases {
        let (p, why) = field_error(&format!("[[faults]]\n{body}\n"));
        assert_eq!(p, path, "{body}");
        assert!(why.contains(problem), "{body}: {why}");
    }
}

#[test]
fn a_fault_can_be_added_with_set_on_a_file_without_faults() {
    let s = from_toml_with_overrides(
        "",
        "t",
        &[
            ("faults.0.kind", "silent"),
            ("faults.0.uav", "uav1"),
            ("faults.0.at_s", "50"),
        ],
    )
    .unwrap();
    assert_eq!(s.faults[0].kind, FaultKind::Silent { uav: 0 });
    assert_eq!(s.faults[0].window.start_s, 50.0);
}
