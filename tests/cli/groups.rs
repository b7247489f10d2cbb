//! The command line on the new factor kinds: `check` prints the kind, `--set` takes the kinds'
//! forms, JSON `q` gives the homogeneous matrices and CSV the documented columns.

use crate::support::nhpid;
use std::path::PathBuf;

fn scratch(name: &str) -> PathBuf {
    crate::support::scratch("cli_groups", name)
}

#[test]
fn se2_set_json_and_csv() {
    let csv = scratch("se2.csv");
    let svg = scratch("se2.svg");
    let _ = std::fs::remove_file(scratch("se2-path.svg"));
    let o = nhpid(&[
        "simulate",
        "specs/unicycle_se2.nhpid",
        "--t-end",
        "0.5",
        "--at",
        "0,0.5",
        "--set",
        "P=se2(0.5, 0.25, 1.5)",
        "--json",
        "-",
        "--csv",
        csv.to_str().unwrap(),
        "--plot",
        svg.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    // the path in the plane is the rigid motion's position
    let path = std::fs::read_to_string(scratch("se2-path.svg")).expect("path plot");
    assert!(path.contains("<svg"));
    let doc: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let q0 = &doc["samples"][0]["q"]["P"];
    let m: Vec<Vec<f64>> = serde_json::from_value(q0.clone()).unwrap();
    let (s, c) = 1.5f64.sin_cos();
    let want = [[c, -s, 0.5], [s, c, 0.25], [0.0, 0.0, 1.0]];
    for i in 0..3 {
        for j in 0..3 {
            assert!((m[i][j] - want[i][j]).abs() < 1e-15, "{m:?}");
        }
    }
    let table = std::fs::read_to_string(&csv).unwrap();
    let header = table.lines().next().unwrap();
    assert!(header.starts_with("t,P_x,P_y,P_theta,vx,vy,w,"), "{header}");
    let row: Vec<f64> = table
        .lines()
        .nth(1)
        .unwrap()
        .split(',')
        .map(|x| x.parse().unwrap())
        .collect();
    assert_eq!(&row[..4], &[0.0, 0.5, 0.25, 1.5]);
    // a number is not a rigid motion, and a rotation vector is not either
    for bad in ["P=1", "P=rotvec(0, 0, 1)"] {
        let o = nhpid(&["simulate", "specs/unicycle_se2.nhpid", "--set", bad]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(
            !o.status.success()
                && err.contains("is a rigid motion: set it with P=se2(x, y, theta)"),
            "{bad}: {err}"
        );
    }
    let o = nhpid(&[
        "simulate",
        "specs/unicycle_se2.nhpid",
        "--set",
        "P=se2(1, 2)",
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && err.contains("se2 takes 3 numbers (x, y, theta)"),
        "{err}"
    );
}

#[test]
fn se3_check_json_and_csv() {
    let o = nhpid(&["check", "specs/spherical_robot_se3.nhpid"]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success() && out.contains("P: SE3(w0, w1, w2, v0, v1, v2)"),
        "{out}"
    );
    let csv = scratch("se3.csv");
    let o = nhpid(&[
        "simulate",
        "specs/spherical_robot_se3.nhpid",
        "--t-end",
        "0.2",
        "--at",
        "0,0.2",
        "--set",
        "P=se3(0, 0, 0.3, 0.1, 0.2, 0)",
        "--json",
        "-",
        "--csv",
        csv.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    let doc: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let m: Vec<Vec<f64>> = serde_json::from_value(doc["samples"][0]["q"]["P"].clone()).unwrap();
    assert_eq!(m.len(), 4);
    assert_eq!(m[3], [0.0, 0.0, 0.0, 1.0]);
    assert_eq!((m[0][3], m[1][3], m[2][3]), (0.1, 0.2, 0.0));
    assert!((m[1][0] - 0.3f64.sin()).abs() < 1e-15);
    let table = std::fs::read_to_string(&csv).unwrap();
    let header = table.lines().next().unwrap();
    assert!(
        header.starts_with("t,P_x,P_y,P_z,P_rx,P_ry,P_rz,w0,"),
        "{header}"
    );
    let row: Vec<f64> = table
        .lines()
        .nth(1)
        .unwrap()
        .split(',')
        .map(|x| x.parse().unwrap())
        .collect();
    assert!((row[6] - 0.3).abs() < 1e-15 && row[1] == 0.1, "{row:?}");
}
