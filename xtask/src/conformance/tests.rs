//! Unit tests of `cargo xtask conformance` (no Python, no shri binary).

use super::*;

#[test]
fn info_and_eval_stderr_are_parsed() {
    let p = "/c/icub.urdf";
    let warn = format!("warning: {p}: joint 'a': no <limit>");
    let err = format!("{warn}\nerror: {p}: invalid URDF: missing `x`\n");
    let reasons = [
        (err.as_str(), "invalid URDF: missing `x`"),
        // clap's errors name no path; without an error line, the last line
        ("error: bad flag\n\n  tip: …\n\nUsage: x\n", "bad flag"),
        ("Traceback\nValueError: bad\n\n", "ValueError: bad"),
        ("error: /o/in.json: samples[0]: x: y\n", "samples[0]: x: y"),
        ("", "no message"),
    ];
    for (stderr, want) in reasons {
        assert_eq!(error_reason(stderr, p), want);
    }
    assert_eq!(warnings(&err), [warn]);
    assert!(warnings("  warning: indented\nerror: x").is_empty());
    let w = [
        format!("warning: {p}: link 'l1': inertia eigenvalue -3.5e-8 clamped to 0"),
        format!("warning: {p}: link 'l2': inertia eigenvalue -1e-9 clamped to 0"),
        "warning: joint \"arm_7_joint\" mimics 'x' x2".to_string(),
    ];
    let k = kinds(&w, p);
    assert_eq!(
        k[0],
        ("link '…': inertia eigenvalue # clamped to #".into(), 2)
    );
    assert_eq!(k[1], ("joint \"…\" mimics '…' x2".into(), 1));
    let infos = [
        ("robot p : 9 joints, …\n  q[0]", Some("p"), Some(9)),
        ("robot a b : x", Some("a b"), None),
        ("", None, None),
    ];
    for (stdout, name, nv) in infos {
        assert_eq!(parse_info(stdout), (name.map(String::from), nv));
    }
    let mimics = [
        ("<joint><mimic joint=\"a\"/></joint>", true),
        ("<joint><mimic\n joint=\"a\"></mimic></joint>", true),
        ("<!--<mimic joint='a'/>--><mimicJoint>a</mimicJoint>", false),
        ("<robot><!-- unterminated <mimic joint=\"a\"/>", false),
    ];
    for (text, want) in mimics {
        assert_eq!(has_mimic(text), want, "{text}");
    }
}

#[test]
fn the_table_has_a_row_per_urdf_and_mode() {
    let bad = json!({"passed": 16, "failed": 1, "checks": [
        {"name": "structure", "ok": true}, {"name": "M", "ok": true, "max_err_over_tol": 3e-15},
        {"name": "C", "ok": false, "max_err_over_tol": 2e-6}, {"name": "q", "ok": true}]});
    let bad = parse_compare(&bad).unwrap();
    assert_eq!(bad.failed_checks, ["C"]);
    let ok = json!({"passed": 17, "failed": 0, "checks": [{"name": "M", "ok": true, "max_err_over_tol": 3.2e-15}]});
    let ok = parse_compare(&ok).unwrap();
    assert!(parse_compare(&json!({"checks": []})).is_err());
    let row = |file: &str, refused: Option<&str>, verdict| Row {
        file: file.into(),
        mode: "independent",
        robot: Some("r".into()),
        nv: refused.is_none().then_some(7),
        refused: refused.map(String::from),
        warnings: vec!["warning: a".into(); 2],
        kinds: vec![("a".into(), 2)],
        verdict,
    };
    let failed = |why: &str, c| Verdict::Failed(why.into(), c);
    let rows = [
        row("a/x.urdf", None, Verdict::Matched(ok)),
        row("b|y.urdf", Some("no <root>"), Verdict::None),
        row("c.urdf", None, failed("shri eval failed: boom", None)),
        row("d.urdf", None, Verdict::Skipped("pinocchio: x".into())),
        row("e.urdf", None, failed("failed: C", Some(bad))),
    ];
    let t = table(&rows);
    let lines: Vec<&str> = t.lines().skip(2).collect();
    let want = [
        "| `a/x.urdf` | r | independent | loaded | 7 | 2: 2× a | 17/17 checks | 3.2e-15 (`M`) |",
        "| `b\\|y.urdf` | r | independent | **refused**: no \\<root> | – | 2: 2× a | – | – |",
        "| `c.urdf` | r | independent | loaded | 7 | 2: 2× a | **shri eval failed: boom** | – |",
        "| `d.urdf` | r | independent | loaded | 7 | 2: 2× a | skipped: pinocchio: x | – |",
        "| `e.urdf` | r | independent | loaded | 7 | 2: 2× a | **16/17 checks**: failed: C | 2.0e-6 (`C`) |",
    ];
    assert_eq!(lines, want);
    let last = "conformance: 4 loaded, 1 refused, 1 matched Pinocchio, 2 failed, 1 skipped";
    assert_eq!(last_line(&rows), last);
    let j = rows[0].to_json();
    assert_eq!(j["pinocchio"], "matched");
    assert_eq!(j["comparison"]["checks_total"], 17);
    assert_eq!(j["warnings"]["count"], 2);
    assert_eq!(rows[1].to_json()["refused_reason"], "no <root>");
    let dates = [
        (0, "1970-01-01 00:00 UTC"),
        (951_782_400 + 3_661, "2000-02-29 01:01 UTC"),
        (1_735_689_599, "2024-12-31 23:59 UTC"),
    ];
    for (secs, want) in dates {
        assert_eq!(utc(secs), want);
    }
}

#[test]
fn urdfs_are_found_recursively_and_sorted() {
    let dir = std::env::temp_dir().join(format!("xtask-conformance-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let files = "b/urdf/x.urdf a.urdf b/y.urdf b/notes.txt c/x.urdf empty/e.txt";
    for f in files.split(' ') {
        let p = dir.join(f);
        std::fs::create_dir_all(p.parent().unwrap()).unwrap();
        std::fs::write(&p, "<robot/>").unwrap();
    }
    let found = find_urdfs(&dir).unwrap();
    let rels: Vec<String> = found.iter().map(|p| relative(p, &dir)).collect();
    assert_eq!(rels, ["a.urdf", "b/urdf/x.urdf", "b/y.urdf", "c/x.urdf"]);
    assert_eq!(file_keys(&rels), ["a", "b__urdf__x", "y", "c__x"]);
    let err = find_urdfs(&dir.join("empty")).unwrap_err();
    assert!(
        err.contains("no *.urdf under") && err.ends_with("empty"),
        "{err}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
