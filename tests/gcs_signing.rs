//! MAVLink 2 signing on the plant's ground-station link (`sixdof run --gcs-key FILE`,
//! `src/link/signing.rs`), judged by pymavlink and MAVProxy, implementations of the spec
//! (mavlink.io, "Message Signing") independent of the plant's, over real sockets:
//! tools/check_signing.py signs as pymavlink does, reads and sets parameters signed and is
//! refused unsigned, with another key and replayed, verifies the plant's signatures, and
//! floods the plant with forgeries while tools/autopilot_standin.py flies it in lockstep.
//! The binding policy (a keyless link off the loopback address refused) and the key file's
//! permissions need no Python.
//!
//! Python: `SIXDOF_PYTHON` with tools/requirements.txt installed; without it those tests
//! print `SKIP:` and pass, unless `CI` is set. Ports and instances from `common::ports`.

mod common;

use common::child_io::{lines_for, lines_of, mavproxy, sixdof_run as plant, wait_for_line};
use common::ports::{free_udp_port, instance};
use common::{KillOnDrop, python_with};
use sixdof::link::codec::Encoder;
use sixdof::link::signing::{Key, Signer};
use std::os::unix::fs::PermissionsExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::sync::mpsc::Receiver;
use std::time::Duration;

/// The key of the tests, as its passphrase (MAVProxy's `signing setup` takes one word).
const PASSPHRASE: &str = "sixdof-signing-test";

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// The key's 32 bytes in hex, as pymavlink takes it: SHA-256 of the passphrase, which the
/// plant derives itself from a passphrase file (checked below, by the plant answering).
fn key_hex() -> String {
    use sha2::{Digest, Sha256};
    hex(&Sha256::digest(PASSPHRASE.as_bytes()))
}

/// A scratch directory of this test process.
fn scratch(what: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("sixdof-signing-{what}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("scratch dir");
    dir
}

/// A key file holding `text`, with permissions `mode`.
fn key_file(dir: &Path, text: &str, mode: u32) -> PathBuf {
    let path = dir.join("gcs.key");
    std::fs::write(&path, text).expect("key file");
    std::fs::set_permissions(&path, std::fs::Permissions::from_mode(mode)).expect("chmod");
    path
}

/// A keyed plant sending its GCS telemetry to 127.0.0.1:`port`, with no autopilot.
fn keyed_plant(key: &Path, port: u16) -> (KillOnDrop, Receiver<String>) {
    plant(&[
        "--airframe",
        "quadx",
        "--instance",
        &instance().to_string(),
        "--gcs",
        &format!("udp:127.0.0.1:{port}"),
        "--gcs-key",
        key.to_str().unwrap(),
    ])
}

/// tools/check_signing.py `args` run to its end.
fn check_signing(python: &str, args: &[&str]) -> Output {
    Command::new(python)
        .arg(Path::new(env!("CARGO_MANIFEST_DIR")).join("tools/check_signing.py"))
        .args(args)
        .stdin(Stdio::null())
        .output()
        .expect("run check_signing.py")
}

/// The script's output, after asserting that it passed.
fn passed(out: &Output, plant_seen: &str) -> String {
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    eprintln!("{text}{}", String::from_utf8_lossy(&out.stderr));
    assert!(
        out.status.success() && text.contains("check_signing: RESULT PASS"),
        "{text}\n--- plant ---\n{plant_seen}"
    );
    text
}

/// The figure `key` of the `check_signing-figures:` line of `text`.
fn figure(text: &str, key: &str) -> f64 {
    text.lines()
        .filter(|l| l.starts_with("check_signing-figures:"))
        .flat_map(|l| l.split_whitespace())
        .find_map(|kv| kv.strip_prefix(&format!("{key}=")))
        .and_then(|v| v.parse().ok())
        .unwrap_or_else(|| panic!("{key} in {text}"))
}

/// The number after `label` in a status line, e.g. `unsigned 2` -> 2.
fn count_after(line: &str, label: &str) -> Option<u64> {
    let rest = &line[line.find(label)? + label.len()..];
    rest.trim_start()
        .split(|c: char| !c.is_ascii_digit() && c != '.')
        .next()?
        .parse::<f64>()
        .ok()
        .map(|v| v as u64)
}

/// The count `label` of the GCS link's drops in a status line (`drops gcs N (unsigned N,
/// bad signature N, replayed N, stale N)`).
fn drops(line: &str, label: &str) -> Option<u64> {
    count_after(&line[line.find("drops gcs")?..], label)
}

/// The plant's next status lines over `wait`, appended to `seen`; the last one.
fn last_status(lines: &Receiver<String>, wait: Duration, seen: &mut String) -> String {
    let got = lines_for(lines, wait);
    for l in &got {
        seen.push_str(l);
        seen.push('\n');
    }
    got.iter()
        .rev()
        .find(|l| l.contains("signed accepted"))
        .cloned()
        .unwrap_or_else(|| panic!("no status line with signing counts:\n{seen}"))
}

/// Start-up: the plant says where it sends; wait for it.
fn wait_started(lines: &Receiver<String>, seen: &mut String) {
    assert!(
        wait_for_line(
            lines,
            "ground station telemetry to",
            Duration::from_secs(10),
            seen
        ),
        "{seen}"
    );
}

/// The plant's frames and pymavlink's `sign_packet` agree byte for byte (header with the
/// signed flag, payload trimmed of trailing zeros, CRC, link id, 48-bit timestamp, the
/// SHA-256-based signature) on a PARAM_SET and a COMMAND_LONG, at the same key, link id,
/// sequence and timestamps (the second frame one 10 us tick after the first, as pymavlink
/// counts).
#[test]
fn the_plants_signatures_are_pymavlinks_byte_for_byte() {
    use mavlink::dialects::common::{
        COMMAND_LONG_DATA, MavCmd, MavMessage, MavParamType, PARAM_SET_DATA,
    };
    let Some(python) = python_with("pymavlink.dialects.v20.common", "pymavlink") else {
        return;
    };
    let t = 123_456_789u64;
    let out = check_signing(
        &python,
        &["sign", "--key", &key_hex(), "--timestamp", &t.to_string()],
    );
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{text}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let theirs: Vec<&str> = text.lines().collect();
    let mut signer = Signer::new(Key::from_passphrase(PASSPHRASE), 0);
    let set = MavMessage::PARAM_SET(PARAM_SET_DATA {
        param_value: 7.0,
        target_system: 200,
        target_component: 1,
        param_id: "SIM_WIND_SPD".into(),
        param_type: MavParamType::MAV_PARAM_TYPE_REAL32,
    });
    let arm = MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
        target_system: 200,
        target_component: 1,
        command: MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
        param1: 1.0,
        ..COMMAND_LONG_DATA::default()
    });
    for (i, m) in [set, arm].iter().enumerate() {
        let mut ours = Vec::new();
        // pymavlink's pack() leaves the sequence at 0; the signer counts the timestamp on
        signer.encode(&mut Encoder::new(255, 190), m, &mut ours, t);
        assert_eq!(hex(&ours), theirs[i], "frame {i}");
    }
}

/// pymavlink with `setup_signing` reads and sets SIM_WIND_SPD on a keyed plant (whose key
/// file holds the passphrase); unsigned, with another key and a kept signed PARAM_SET
/// replayed, a set and a read are refused: never answered, the value read back signed
/// unchanged, each counted on the status line (exactly what was sent: 2 unsigned, 2 with
/// the other key, 1 replay) and said on stderr once per source and kind.
#[test]
fn pymavlink_sets_parameters_signed_and_is_refused_unsigned_with_another_key_and_replayed() {
    let Some(python) = python_with("pymavlink.dialects.v20.common", "pymavlink") else {
        return;
    };
    let dir = scratch("params");
    let key = key_file(&dir, &format!("{PASSPHRASE}\n"), 0o600);
    let port = free_udp_port();
    let (_plant, lines) = keyed_plant(&key, port);
    let mut seen = String::new();
    wait_started(&lines, &mut seen);
    let other = hex(&[7u8; 32]);
    let out = check_signing(
        &python,
        &[
            "params",
            "--port",
            &port.to_string(),
            "--key",
            &key_hex(),
            "--wrong-key",
            &other,
        ],
    );
    let text = passed(&out, &seen);
    assert_eq!(figure(&text, "value"), 5.5);
    let status = last_status(&lines, Duration::from_millis(2500), &mut seen);
    std::fs::remove_dir_all(&dir).ok();
    for (label, want) in [
        ("unsigned", "unsigned_sent"),
        ("bad signature", "bad_signature_sent"),
        ("replayed", "replayed_sent"),
    ] {
        assert_eq!(
            drops(&status, label),
            Some(figure(&text, want) as u64),
            "{label} in: {status}"
        );
    }
    assert_eq!(drops(&status, "stale"), Some(0), "{status}");
    let said: Vec<&str> = seen
        .lines()
        .filter(|l| l.contains("dropped a message from"))
        .collect();
    assert_eq!(
        said.len(),
        3,
        "one line per kind of drop from one source:\n{seen}"
    );
    for kind in ["unsigned", "badly signed", "replayed"] {
        assert_eq!(
            said.iter()
                .filter(|l| l.contains(&format!(": {kind}")))
                .count(),
            1,
            "{kind}:\n{seen}"
        );
    }
}

/// pymavlink's verifier (`check_signature`, its per-stream replay check included) accepts
/// the signatures of 1,000 plant messages and rejects none; the plant's timestamps are the
/// wall clock's (within 5 s); and a restarted plant signs after its last timestamp of the
/// run before (wall clock based: never back across a restart, with nothing stored).
#[test]
fn pymavlink_verifies_1000_plant_signatures_and_timestamps_go_on_across_a_restart() {
    let Some(python) = python_with("pymavlink.dialects.v20.common", "pymavlink") else {
        return;
    };
    let dir = scratch("verify");
    let key = key_file(&dir, PASSPHRASE, 0o600);
    let mut runs = Vec::new();
    for count in [1000, 50] {
        let port = free_udp_port();
        let (plant, lines) = keyed_plant(&key, port);
        let mut seen = String::new();
        wait_started(&lines, &mut seen);
        let out = check_signing(
            &python,
            &[
                "verify",
                "--port",
                &port.to_string(),
                "--key",
                &key_hex(),
                "--count",
                &count.to_string(),
            ],
        );
        let text = passed(&out, &seen);
        assert!(figure(&text, "good") >= count as f64, "{text}");
        assert_eq!(figure(&text, "bad"), 0.0, "{text}");
        runs.push((
            figure(&text, "first_timestamp"),
            figure(&text, "last_timestamp"),
        ));
        drop(plant);
    }
    std::fs::remove_dir_all(&dir).ok();
    let ((_, last_before), (first_after, _)) = (runs[0], runs[1]);
    assert!(
        first_after > last_before,
        "the restarted plant's first timestamp {first_after} after the last one before {last_before}"
    );
}

/// What `sixdof run ARGS` says on stderr within `limit`, and its exit code (None: still
/// running then, killed).
fn start_up(args: &[&str], limit: Duration) -> (Option<i32>, String) {
    let (mut child, lines) = plant(args);
    let mut seen = String::new();
    let started = wait_for_line(&lines, "ground station telemetry to", limit, &mut seen);
    let code = if started {
        None
    } else {
        child
            .wait_for(Duration::from_secs(5))
            .and_then(|s| s.code())
    };
    drop(child);
    seen.push_str(&lines_for(&lines, Duration::from_millis(300)).join("\n"));
    (code, seen)
}

/// The binding policy: a plant bound to 127.0.0.2 (a loopback address, not the loopback
/// address 127.0.0.1) with a keyless GCS link refuses to start (exit 2, saying why and
/// naming --gcs-key and --gcs-insecure), and so does one sending its GCS telemetry to
/// 127.0.0.2; --gcs-insecure starts it (with a warning), and so does a key.
#[test]
fn a_keyless_gcs_link_on_127_0_0_2_is_refused_unless_gcs_insecure_or_a_key() {
    let dir = scratch("bind");
    let key = key_file(&dir, PASSPHRASE, 0o600);
    let port = free_udp_port().to_string();
    let instance = instance().to_string();
    let to_lo = format!("udp:127.0.0.1:{port}");
    let to_2 = format!("udp:127.0.0.2:{port}");
    let run = |extra: &[&str]| {
        let mut args = vec!["--airframe", "quadx", "--instance", &instance, "--quiet"];
        args.extend_from_slice(extra);
        start_up(&args, Duration::from_secs(10))
    };
    for refused in [
        vec!["--bind", "127.0.0.2", "--gcs", &to_lo],
        vec!["--gcs", &to_2],
    ] {
        let (code, said) = run(&refused);
        assert_eq!(code, Some(2), "{refused:?} refused:\n{said}");
        assert!(
            said.contains("not the loopback address")
                && said.contains("--gcs-key")
                && said.contains("--gcs-insecure"),
            "{refused:?}:\n{said}"
        );
    }
    let (code, said) = run(&["--bind", "127.0.0.2", "--gcs", &to_lo, "--gcs-insecure"]);
    assert_eq!(code, None, "--gcs-insecure starts:\n{said}");
    assert!(said.contains("acts on unsigned messages"), "{said}");
    let key = key.to_str().unwrap();
    let (code, said) = run(&["--bind", "127.0.0.2", "--gcs", &to_lo, "--gcs-key", key]);
    assert_eq!(code, None, "a key starts:\n{said}");
    let (code, said) = run(&["--gcs", &to_lo]);
    assert_eq!(code, None, "the loopback address needs no key:\n{said}");
    std::fs::remove_dir_all(&dir).ok();
}

/// A key file its group or others may read (or write) is refused, as ssh refuses such a
/// private key, and so is an empty one; both exit 2 before any socket is bound.
#[test]
fn a_key_file_others_may_read_or_an_empty_one_is_refused() {
    let dir = scratch("perm");
    let port = free_udp_port().to_string();
    let to_lo = format!("udp:127.0.0.1:{port}");
    let instance = instance().to_string();
    for (text, mode, says) in [
        (PASSPHRASE, 0o644, "are too open"),
        (PASSPHRASE, 0o640, "are too open"),
        (PASSPHRASE, 0o602, "are too open"),
        (" \n", 0o600, "the key file is empty"),
    ] {
        let key = key_file(&dir, text, mode);
        let (code, said) = start_up(
            &[
                "--instance",
                &instance,
                "--gcs",
                &to_lo,
                "--gcs-key",
                key.to_str().unwrap(),
                "--quiet",
            ],
            Duration::from_secs(10),
        );
        assert_eq!(code, Some(2), "mode {mode:o}:\n{said}");
        assert!(
            said.contains(says) && said.contains("--gcs-key"),
            "mode {mode:o}:\n{said}"
        );
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// MAVProxy, scripted as a user types it, on a plant keyed with the passphrase: unsigned it
/// gets no parameters; after `signing setup PASSPHRASE` it fetches them and `param set
/// SIM_WIND_SPD 7` changes the plant's wind (the plant's status line says so); after
/// `signing disable`, `param set SIM_WIND_SPD 3` fails (MAVProxy says so) and the value
/// stays 7.
#[test]
fn mavproxy_sets_a_parameter_after_signing_setup_and_cannot_without_it() {
    use std::io::Write;
    let Some(python) = python_with(
        "pymavlink, MAVProxy.modules.lib.mp_module",
        "MAVProxy/pymavlink",
    ) else {
        return;
    };
    let dir = scratch("mavproxy");
    let key = key_file(&dir, PASSPHRASE, 0o600);
    let port = free_udp_port();
    let (_plant, plant_lines) = keyed_plant(&key, port);
    let mut plant_seen = String::new();
    wait_started(&plant_lines, &mut plant_seen);
    let mut mp = KillOnDrop {
        child: mavproxy(&python, &["--master", &format!("udp:127.0.0.1:{port}")]),
        name: "MAVProxy",
    };
    let mp_lines = lines_of(mp.child.stdout.take().unwrap());
    let mut stdin = mp.child.stdin.take().unwrap();
    let mut seen = String::new();
    let received = format!("Received {} parameters", sixdof::sim::params::PARAMS.len());
    assert!(
        wait_for_line(
            &mp_lines,
            "Detected vehicle",
            Duration::from_secs(20),
            &mut seen
        ),
        "MAVProxy sees the plant's signed HEARTBEAT without a key:\n{seen}"
    );
    let unsigned_fetch = wait_for_line(&mp_lines, &received, Duration::from_secs(5), &mut seen);
    assert!(!unsigned_fetch, "unsigned, no parameters:\n{seen}");
    writeln!(stdin, "signing setup {PASSPHRASE}").unwrap();
    writeln!(stdin, "param fetch").unwrap();
    assert!(
        wait_for_line(&mp_lines, &received, Duration::from_secs(30), &mut seen),
        "signed, the parameters:\n{seen}\n--- plant ---\n{plant_seen}"
    );
    writeln!(stdin, "param set SIM_WIND_SPD 7").unwrap();
    assert!(
        wait_for_line(
            &plant_lines,
            "last param SIM_WIND_SPD=7 ",
            Duration::from_secs(10),
            &mut plant_seen
        ),
        "the plant took MAVProxy's signed PARAM_SET:\n{plant_seen}\n--- MAVProxy ---\n{seen}"
    );
    writeln!(stdin, "signing disable").unwrap();
    writeln!(stdin, "param set SIM_WIND_SPD 3").unwrap();
    let failed = wait_for_line(
        &mp_lines,
        "Failed to set SIM_WIND_SPD to 3",
        Duration::from_secs(20),
        &mut seen,
    );
    let status = last_status(&plant_lines, Duration::from_millis(1500), &mut plant_seen);
    drop(mp);
    std::fs::remove_dir_all(&dir).ok();
    assert!(failed, "unsigned again, MAVProxy's set fails:\n{seen}");
    assert!(status.contains("last param SIM_WIND_SPD=7 "), "{status}");
    assert!(
        drops(&status, "unsigned").is_some_and(|n| n > 0),
        "{status}"
    );
    assert!(
        plant_seen.contains(": unsigned"),
        "the plant said it dropped MAVProxy's unsigned messages:\n{plant_seen}"
    );
}

/// 100,000 forged or mutated frames (tools/check_signing.py fuzz: bit flips with the CRC
/// left or made good again, replays, other keys, stale new streams, unsigned v2 and v1,
/// carrying PARAM_SET of SIM_WIND_SPD, SIM_ENGINE_FAIL and SIM_GPS_DISABLE, arming and
/// MANUAL_CONTROL) sent at a keyed plant over 20 s while the pymavlink stand-in flies it
/// in lockstep at real time: none is accepted (the plant's count of accepted frames is
/// exactly the script's legitimate reads), the parameters read back are unchanged, the
/// plant neither panics nor exits, and the stand-in's flight passes all its checks (a 5 m
/// hover held within 0.5 m, no frame lost, the plant never ahead of the lockstep). The
/// real-time factor and the lockstep timeouts are printed for the note.
#[test]
fn forged_and_mutated_frames_are_never_acted_on_and_the_lockstep_holds() {
    let Some(python) = python_with("pymavlink.dialects.v20.common", "pymavlink") else {
        return;
    };
    let dir = scratch("fuzz");
    let key = key_file(&dir, PASSPHRASE, 0o600);
    let port = free_udp_port();
    let instance = instance();
    let (mut plant, lines) = plant(&[
        "--airframe",
        "quadx",
        "--instance",
        &instance.to_string(),
        "--gcs",
        &format!("udp:127.0.0.1:{port}"),
        "--gcs-key",
        key.to_str().unwrap(),
    ]);
    let mut seen = String::new();
    wait_started(&lines, &mut seen);
    let standin_log = dir.join("standin.log");
    let log = std::fs::File::create(&standin_log).expect("stand-in log");
    let mut standin = KillOnDrop {
        child: Command::new(&python)
            .arg(Path::new(env!("CARGO_MANIFEST_DIR")).join("tools/autopilot_standin.py"))
            .args(["--instance", &instance.to_string()])
            .args(["--duration", "30", "--target-alt", "5", "--expect-alt", "5"])
            .args([
                "--tol",
                "0.5",
                "--connect-timeout",
                "15",
                "--wall-timeout",
                "90",
            ])
            .stdin(Stdio::null())
            .stdout(log.try_clone().unwrap())
            .stderr(log)
            .spawn()
            .expect("start the stand-in"),
        name: "autopilot_standin.py",
    };
    assert!(
        wait_for_line(&lines, "PX4 lockstep", Duration::from_secs(20), &mut seen),
        "{seen}"
    );
    let fuzz = check_signing(
        &python,
        &[
            "fuzz",
            "--port",
            &port.to_string(),
            "--key",
            &key_hex(),
            "--count",
            "100000",
            "--seconds",
            "20",
        ],
    );
    let standin_exit = standin.wait_for(Duration::from_secs(80));
    let status = last_status(&lines, Duration::from_millis(2500), &mut seen);
    let plant_exit = plant.exited();
    drop(plant);
    let standin_text = std::fs::read_to_string(&standin_log).unwrap_or_default();
    std::fs::remove_dir_all(&dir).ok();
    let text = passed(&fuzz, &seen);
    eprintln!("{standin_text}");
    assert!(
        plant_exit.is_none(),
        "the plant exited: {plant_exit:?}\n{seen}"
    );
    assert!(
        standin_exit.is_some_and(|s| s.success()) && standin_text.contains("standin: RESULT PASS"),
        "the stand-in's lockstep flight:\n{standin_text}\n--- plant ---\n{seen}"
    );
    assert_eq!(
        count_after(&status, "signed accepted"),
        Some(figure(&text, "legit") as u64),
        "only the script's legitimate reads accepted: {status}"
    );
    for kind in ["unsigned", "bad signature", "replayed", "stale"] {
        assert!(
            drops(&status, kind).is_some_and(|n| n > 0),
            "{kind} drops counted: {status}"
        );
    }
    // the figures of the note: the real-time factor in lockstep, the lockstep timeouts
    let rtf: Vec<f64> = seen
        .lines()
        .filter(|l| l.contains("PX4 lockstep"))
        .filter_map(|l| l.split(" | ").nth(1)?.split('x').next()?.parse().ok())
        .collect();
    let timeouts = seen
        .lines()
        .find(|l| l.contains("autopilot disconnected"))
        .and_then(|l| count_after(l, "lockstep_timeouts="));
    let counted = count_after(&status, "drops gcs").unwrap_or(0);
    eprintln!(
        "signing-fuzz figures: real-time factor in lockstep min {:.3} mean {:.3} over {} s; \
         lockstep timeouts {timeouts:?}; GCS drops counted {counted} of 100000 sent; {status}",
        rtf.iter().cloned().fold(f64::INFINITY, f64::min),
        rtf.iter().sum::<f64>() / rtf.len().max(1) as f64,
        rtf.len()
    );
    assert_eq!(timeouts, Some(0), "lockstep timeouts:\n{seen}");
}
