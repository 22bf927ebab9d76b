//! End-to-end tests of the `dlkf` binary: happy paths, --help, live piping, and every kind of
//! malformed input (one clear stderr line, non-zero exit, no panic, no output file left behind).

use assert_cmd::Command;
use std::ffi::OsStr;
use std::io::{BufRead, BufReader, Write};
use std::path::{Path, PathBuf};
use std::process::Stdio;
use std::sync::mpsc;
use std::time::Duration;

const HEADER9: &str = "t,gx,gy,gz,ax,ay,az,mx,my,mz,qw,qx,qy,qz,movement";

/// A level sensor at rest facing north in NED (FRD body): truth is the identity.
fn rest_rows(n: usize) -> String {
    let mut s = format!("{HEADER9}\n");
    for k in 0..n {
        let movement = u8::from(k >= n / 2);
        s.push_str(&format!(
            "{},0.001,-0.002,0.0005,0.01,-0.02,-9.80665,20.0,0.1,45.0,1,0,0,0,{movement}\n",
            k as f64 * 0.01
        ));
    }
    s
}

/// A gzip file with one stored (uncompressed) deflate block, so no compression crate is needed.
fn gzip_stored(data: &[u8]) -> Vec<u8> {
    assert!(data.len() < 65_535);
    let crc = data.iter().fold(!0u32, |mut c, &b| {
        c ^= u32::from(b);
        for _ in 0..8 {
            c = if c & 1 == 1 {
                (c >> 1) ^ 0xEDB8_8320
            } else {
                c >> 1
            };
        }
        c
    }) ^ !0u32;
    let len = data.len() as u16;
    let mut out = vec![0x1f, 0x8b, 8, 0, 0, 0, 0, 0, 0, 255, 0x01];
    out.extend_from_slice(&len.to_le_bytes());
    out.extend_from_slice(&(!len).to_le_bytes());
    out.extend_from_slice(data);
    out.extend_from_slice(&crc.to_le_bytes());
    out.extend_from_slice(&(data.len() as u32).to_le_bytes());
    out
}

fn dlkf() -> Command {
    Command::cargo_bin("dlkf").expect("binary built")
}

/// `dlkf filter -i INPUT -o OUTPUT`, for further options.
fn filter(input: impl AsRef<OsStr>, output: impl AsRef<OsStr>) -> Command {
    let mut c = dlkf();
    c.arg("filter").arg("-i").arg(input).arg("-o").arg(output);
    c
}

/// The standard error of a finished command, as text.
fn stderr(a: &assert_cmd::assert::Assert) -> String {
    String::from_utf8(a.get_output().stderr.clone()).unwrap()
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn entries(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

/// Runs `dlkf filter` on `input` saved as `name`, expecting success: its standard error and the
/// output file's text.
fn filter_succeeds(name: &str, input: &str) -> (String, String) {
    let dir = tempfile::tempdir().unwrap();
    let input_path = write(dir.path(), name, input);
    let out = dir.path().join("out.csv");
    let a = filter(&input_path, &out).assert().success();
    (stderr(&a), std::fs::read_to_string(&out).unwrap())
}

/// Runs `dlkf filter` on `input_text` and checks the failure contract; returns the stderr line.
fn filter_fails(name: &str, input: &[u8], extra: &[&str]) -> String {
    let dir = tempfile::tempdir().unwrap();
    let input_path = dir.path().join(name);
    std::fs::write(&input_path, input).unwrap();
    let out = dir.path().join("out.csv");
    let a = filter(&input_path, &out).args(extra).assert().failure();
    let stderr = stderr(&a);
    let lines: Vec<&str> = stderr.lines().filter(|l| !l.trim().is_empty()).collect();
    assert_eq!(
        lines.len(),
        1,
        "exactly one stderr line expected, got: {stderr}"
    );
    assert!(
        !stderr.contains("panicked") && !stderr.contains("backtrace"),
        "{stderr}"
    );
    assert!(lines[0].starts_with("dlkf: error: "), "{stderr}");
    assert!(
        lines[0].contains(name),
        "message must name the file: {stderr}"
    );
    assert_eq!(
        entries(dir.path()),
        vec![name.to_string()],
        "no output or temp file may remain"
    );
    lines[0].to_string()
}

#[test]
fn help_lists_subcommands_and_options() {
    let out = dlkf()
        .arg("--help")
        .assert()
        .success()
        .get_output()
        .stdout
        .clone();
    let text = String::from_utf8(out).unwrap();
    for sub in ["filter", "eval", "plot", "settings", "bench"] {
        assert!(text.contains(sub), "{text}");
    }
    let out = dlkf()
        .args(["filter", "--help"])
        .assert()
        .success()
        .get_output()
        .stdout
        .clone();
    let text = String::from_utf8(out).unwrap();
    for opt in [
        "--input",
        "--output",
        "--settings",
        "--method",
        "--frame",
        "--no-mag",
        "--gyro-unit",
        "--accel-unit",
        "--declination",
        "--columns",
        "--calib",
        "--strict",
    ] {
        assert!(text.contains(opt), "missing {opt}: {text}");
    }
}

#[test]
fn filter_then_eval_recovers_a_level_sensor_at_rest() {
    let dir = tempfile::tempdir().unwrap();
    let input = write(dir.path(), "rest.csv", &rest_rows(400));
    let est = dir.path().join("est.csv");
    filter(&input, &est).assert().success();
    let text = std::fs::read_to_string(&est).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next().unwrap(),
        "t,qw,qx,qy,qz,roll_deg,pitch_deg,yaw_deg,accel_used,mag_used,tilt_std_deg,heading_std_deg"
    );
    assert_eq!(lines.count(), 400, "one output row per input row");
    let out = dlkf()
        .arg("eval")
        .arg("--estimate")
        .arg(&est)
        .arg("--truth")
        .arg(&input)
        .args(["--mask", "movement", "--json"])
        .assert()
        .success()
        .get_output()
        .stdout
        .clone();
    let v: serde_json::Value = serde_json::from_slice(&out).unwrap();
    assert_eq!(v["files"], 1);
    assert_eq!(v["samples"], 200, "mask keeps the second half");
    let keys: Vec<&str> = v["rmse_deg"]
        .as_object()
        .unwrap()
        .keys()
        .map(String::as_str)
        .collect();
    assert_eq!(keys.len(), 6);
    for k in ["roll", "pitch", "yaw", "total", "heading", "inclination"] {
        // accel (0.01, -0.02) m/s² → tilt 0.13°; mag east 0.1 µT of 20 → heading 0.29°
        let e = v["rmse_deg"][k].as_f64().unwrap();
        assert!(e < 0.5, "{k}: {e}");
    }
    assert_eq!(v["per_file"].as_array().unwrap().len(), 1);
}

#[test]
fn eval_table_and_mean_over_two_pairs() {
    let dir = tempfile::tempdir().unwrap();
    let truth = write(dir.path(), "truth.csv", "qw,qx,qy,qz\n1,0,0,0\n1,0,0,0\n");
    let c = (1f64.to_radians() / 2.0).cos();
    let s = (1f64.to_radians() / 2.0).sin();
    let a = write(
        dir.path(),
        "a.csv",
        &format!("qw,qx,qy,qz\n{c},0,0,{s}\n{c},0,0,{s}\n"),
    );
    let b = write(
        dir.path(),
        "b.csv",
        &format!("qw,qx,qy,qz\n{c},0,0,{s}\n{c},0,0,-{s}\n"),
    );
    let json = dlkf()
        .arg("eval")
        .arg("--estimate")
        .arg(&a)
        .arg("--truth")
        .arg(&truth)
        .arg("--estimate")
        .arg(&b)
        .arg("--truth")
        .arg(&truth)
        .arg("--json")
        .assert()
        .success()
        .get_output()
        .stdout
        .clone();
    let v: serde_json::Value = serde_json::from_slice(&json).unwrap();
    assert_eq!(v["files"], 2);
    assert_eq!(v["samples"], 4);
    assert!((v["rmse_deg"]["heading"].as_f64().unwrap() - 1.0).abs() < 1e-6);
    assert!((v["rmse_deg"]["yaw"].as_f64().unwrap() - 1.0).abs() < 1e-6);
    assert!(v["rmse_deg"]["inclination"].as_f64().unwrap() < 1e-6);
    let table = dlkf()
        .arg("eval")
        .arg("--estimate")
        .arg(&a)
        .arg("--truth")
        .arg(&truth)
        .arg("--estimate")
        .arg(&b)
        .arg("--truth")
        .arg(&truth)
        .assert()
        .success()
        .get_output()
        .stdout
        .clone();
    let table = String::from_utf8(table).unwrap();
    assert!(
        table.contains("a.csv") && table.contains("b.csv") && table.contains("mean of 2"),
        "{table}"
    );
    dlkf()
        .arg("eval")
        .arg("--estimate")
        .arg(&a)
        .arg("--estimate")
        .arg(&b)
        .arg("--truth")
        .arg(&truth)
        .assert()
        .failure();
}

#[test]
fn six_axis_input_column_map_units_and_gzip() {
    let dir = tempfile::tempdir().unwrap();
    let mut text = String::from("time,wx,wy,wz,ax,ay,az,other\n");
    for k in 0..50 {
        text.push_str(&format!("{},0.1,0,0,0,0,-1,x\n", k as f64 * 0.01));
    }
    let input = dir.path().join("six.csv.gz");
    std::fs::write(&input, gzip_stored(text.as_bytes())).unwrap();
    let out = dir.path().join("out.csv");
    filter(&input, &out)
        .args([
            "--columns",
            "t=time,gx=wx,gy=wy,gz=wz",
            "--gyro-unit",
            "deg/s",
            "--accel-unit",
            "g",
        ])
        .assert()
        .success();
    let text = std::fs::read_to_string(&out).unwrap();
    let last: Vec<&str> = text.lines().last().unwrap().split(',').collect();
    assert_eq!(last.len(), 12);
    assert_eq!(last[7], "", "no heading without magnetometer");
    assert_eq!(last[11], "", "no heading uncertainty without magnetometer");
    assert_eq!(last[9], "0", "mag_used");
    // 0.1 °/s about x for 0.49 s: roll ≈ 0.049°, far below the 1° a rad/s reading would give.
    let roll: f64 = last[5].parse().unwrap();
    assert!(roll.abs() < 0.1, "{roll}");
}

#[test]
fn settings_print_default_is_accepted_by_check_and_filter() {
    let dir = tempfile::tempdir().unwrap();
    let out = dlkf()
        .args(["settings", "--print-default"])
        .assert()
        .success()
        .get_output()
        .stdout
        .clone();
    let path = dir.path().join("s.toml");
    std::fs::write(&path, &out).unwrap();
    dlkf()
        .args(["settings", "--check"])
        .arg(&path)
        .assert()
        .success();
    let input = write(dir.path(), "rest.csv", &rest_rows(20));
    filter(&input, dir.path().join("o.csv"))
        .arg("--settings")
        .arg(&path)
        .args(["--method", "zhu", "--frame", "enu"])
        .assert()
        .success();
    let paper = dlkf()
        .args(["settings", "--print-paper"])
        .assert()
        .success()
        .get_output()
        .stdout
        .clone();
    let paper_path = dir.path().join("paper.toml");
    std::fs::write(&paper_path, &paper).unwrap();
    let text = String::from_utf8(paper).unwrap();
    assert!(
        text.contains("rest_bias = false") && text.contains("magnetic_model = \"vector\""),
        "{text}"
    );
    dlkf()
        .args(["settings", "--check"])
        .arg(&paper_path)
        .assert()
        .success();
    let bad = write(dir.path(), "bad.toml", "gravty = 9.8\n");
    let a = dlkf()
        .args(["settings", "--check"])
        .arg(&bad)
        .assert()
        .failure();
    let err = stderr(&a);
    assert!(err.contains("bad.toml") && err.contains("gravty"), "{err}");
}

#[test]
fn plot_writes_png_and_svg() {
    let dir = tempfile::tempdir().unwrap();
    let input = write(dir.path(), "rest.csv", &rest_rows(100));
    let est = dir.path().join("est.csv");
    filter(&input, &est).assert().success();
    for name in ["f.png", "f.svg"] {
        let fig = dir.path().join(name);
        dlkf()
            .arg("plot")
            .arg("--estimate")
            .arg(&est)
            .arg("--truth")
            .arg(&input)
            .args(["--mask", "movement", "-o"])
            .arg(&fig)
            .assert()
            .success();
        let bytes = std::fs::read(&fig).unwrap();
        assert!(bytes.len() > 1000, "{name}");
    }
    let plot = |estimate: &Path, output: &str| {
        let mut c = dlkf();
        c.arg("plot").arg("--estimate").arg(estimate).arg("-o");
        c.arg(dir.path().join(output));
        c
    };
    plot(&est, "f.gif").assert().failure();
    // a time axis that goes back is refused, with or without a truth
    let back = write(
        dir.path(),
        "back.csv",
        "t,qw,qx,qy,qz\n0,1,0,0,0\n0.02,1,0,0,0\n0.01,1,0,0,0\n",
    );
    for truth in [None, Some(&back)] {
        let mut c = plot(&back, "b.svg");
        if let Some(t) = truth {
            c.arg("--truth").arg(t);
        }
        let err = stderr(&c.assert().failure());
        assert!(
            err.trim_end().ends_with("back.csv: line 4: column `t`: timestamp 0.01 s, expected finite timestamps that increase strictly"),
            "{err}"
        );
        assert!(!dir.path().join("b.svg").exists());
    }
    // an estimate with no quaternion at all (a filter that never initialised) is refused: it
    // drew empty panels
    let empty = write(dir.path(), "empty.csv", "t,qw,qx,qy,qz\n0,,,,\n1,,,,\n");
    let err = stderr(&plot(&empty, "e.png").assert().failure());
    assert!(
        err.trim_end().ends_with("empty.csv: no estimate to plot, expected at least one row with finite qw,qx,qy,qz (every row's are empty or NaN)"),
        "{err}"
    );
    assert!(!dir.path().join("e.png").exists());
    // an estimate with no time in common with the truth is refused, as by eval (it drew an
    // empty error panel)
    let shifted = write(
        dir.path(),
        "shifted.csv",
        "t,qw,qx,qy,qz\n0.0005,1,0,0,0\n0.0105,1,0,0,0\n",
    );
    let truth = write(
        dir.path(),
        "truth.csv",
        "t,qw,qx,qy,qz\n0,1,0,0,0\n0.01,1,0,0,0\n0.02,1,0,0,0\n",
    );
    let err = stderr(
        &plot(&shifted, "s.svg")
            .arg("--truth")
            .arg(&truth)
            .assert()
            .failure(),
    );
    assert!(err.contains("no timestamps in common"), "{err}");
    assert!(!dir.path().join("s.svg").exists());
}

#[test]
fn bench_json_has_every_configuration() {
    let out = dlkf()
        .args(["bench", "--samples", "2000", "--repeats", "1", "--json"])
        .assert()
        .success()
        .get_output()
        .stdout
        .clone();
    let v: serde_json::Value = serde_json::from_slice(&out).unwrap();
    for k in [
        "dual9d_f64",
        "dual6d_f64",
        "zhu_f64",
        "dual9d_f32",
        "dual6d_f32",
        "zhu_f32",
    ] {
        let ns = v["ns_per_update"][k].as_f64().unwrap();
        assert!(ns > 0.0 && ns < 1e6, "{k}: {ns}");
    }
}

#[test]
fn a_reader_that_stops_early_ends_the_filter_quietly() {
    // `dlkf filter … -o -` on `text`, its output read by `reader`: the exit status and the
    // standard error
    let run = |text: &str, reader: &dyn Fn(std::process::ChildStdout)| {
        let dir = tempfile::tempdir().unwrap();
        let input = write(dir.path(), "long.csv", text);
        let mut child = std::process::Command::new(assert_cmd::cargo::cargo_bin("dlkf"))
            .args(["filter", "--output", "-", "--input"])
            .arg(&input)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        reader(child.stdout.take().unwrap());
        let out = child.wait_with_output().unwrap();
        (out.status, String::from_utf8(out.stderr).unwrap())
    };
    // as `| head -100`: far more output than a pipe buffers, a reader that takes 100 lines and
    // closes its end, and a NaN row on line 5, so read before: its warning is still given
    let text = rest_rows(50_000).replacen("0.03,0.001", "0.03,nan", 1);
    let (status, err) = run(&text, &|out| {
        let lines: Vec<String> = BufReader::new(out)
            .lines()
            .take(100)
            .map(Result::unwrap)
            .collect();
        assert!(
            lines[0].starts_with("t,qw") && lines.len() == 100,
            "{lines:?}"
        );
    });
    assert!(status.success(), "{status:?}: {err}");
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.contains("skipped 1 row(s) with NaN"), "{err}");
    // a reader gone at once (usually before the header is written)
    let (status, err) = run(&rest_rows(50_000), &drop);
    assert!(status.success() && err.is_empty(), "{status:?}: {err}");
}

/// `dlkf` with `args` running on a pipe: its standard input, and the lines of its standard
/// output (or, with `stderr`, of its standard error) as they arrive.
struct Live {
    child: std::process::Child,
    stdin: std::process::ChildStdin,
    lines: mpsc::Receiver<String>,
    reader: std::thread::JoinHandle<()>,
}

impl Live {
    fn spawn(args: &[&str], stderr: bool) -> Self {
        let piped = || Stdio::piped();
        let mut child = std::process::Command::new(assert_cmd::cargo::cargo_bin("dlkf"))
            .args(args)
            .stdin(piped())
            .stdout(if stderr { Stdio::null() } else { piped() })
            .stderr(if stderr { piped() } else { Stdio::null() })
            .spawn()
            .unwrap();
        let stdin = child.stdin.take().unwrap();
        let out: Box<dyn std::io::Read + Send> = if stderr {
            Box::new(child.stderr.take().unwrap())
        } else {
            Box::new(child.stdout.take().unwrap())
        };
        let (tx, lines) = mpsc::channel();
        let reader = std::thread::spawn(move || {
            for line in BufReader::new(out).lines() {
                if tx.send(line.unwrap()).is_err() {
                    break;
                }
            }
        });
        Self {
            child,
            stdin,
            lines,
            reader,
        }
    }

    /// The next line, waiting at most 10 s.
    fn next(&self, what: &str) -> String {
        self.lines
            .recv_timeout(Duration::from_secs(10))
            .expect(what)
    }

    /// Closes the input: whether the command succeeded, and the lines it wrote after those read.
    fn finish(self) -> (bool, Vec<String>) {
        drop(self.stdin);
        let mut child = self.child;
        let ok = child.wait().unwrap().success();
        self.reader.join().unwrap();
        (ok, self.lines.try_iter().collect())
    }
}

#[test]
fn live_pipe_answers_each_line_before_the_next_is_sent() {
    let mut live = Live::spawn(&["filter", "--input", "-", "--output", "-"], false);
    writeln!(live.stdin, "{HEADER9}").unwrap();
    live.stdin.flush().unwrap();
    let first = rest_rows(5);
    for (k, line) in first.lines().skip(1).enumerate() {
        writeln!(live.stdin, "{line}").unwrap();
        live.stdin.flush().unwrap();
        if k == 0 {
            let header = live.next("header before the first estimate");
            assert!(header.starts_with("t,qw"), "{header}");
        }
        let out = live.next("estimate arrives while input is still open");
        let t_out: f64 = out.split(',').next().unwrap().parse().unwrap();
        assert_eq!(t_out, k as f64 * 0.01);
        std::thread::sleep(Duration::from_millis(20));
    }
    assert!(live.finish().0);
}

/// A serial port's stream, joined after its header went by (`--header`), with the lines such a
/// stream has: a truncated first line, a boot banner and a repeated header after the sender
/// restarted, a trailing comma, bytes that are not text, a duplicate timestamp, a row out of
/// order. With `--skip-bad-rows` each is skipped and counted (the first said at once), and the
/// restarted clock starts a new time base; without it the first ends the command.
#[test]
fn a_live_stream_with_bad_lines_is_read_with_skip_bad_rows() {
    let rows: Vec<String> = rest_rows(20).lines().skip(1).map(str::to_string).collect();
    let mut text = b"0.001,-0.002\n".to_vec(); // the tail of a line cut by joining
    for (k, row) in rows.iter().enumerate() {
        match k {
            5 => text.extend_from_slice(format!("{row},\n").as_bytes()), // trailing comma
            8 => text.extend_from_slice(b"\xff\xfe0.08,1,2\n"),
            10 => {
                // the sender restarts: banner, header, its clock from 0 again
                text.extend_from_slice(format!("IMU v1.2 ready\n{HEADER9}\n").as_bytes());
            }
            _ => {}
        }
        // the clock restarts 10 s back
        let (t, rest) = row.split_once(',').unwrap();
        let t: f64 = t.parse::<f64>().unwrap() + if k < 10 { 10.0 } else { -0.1 };
        text.extend_from_slice(format!("{},{rest}\n", dlkf_io::Shortest(t)).as_bytes());
        if k == 14 {
            // a duplicate timestamp (skipped), and a row 5 ms back: out of order, a new time base
            text.extend_from_slice(format!("{},{rest}\n", dlkf_io::Shortest(t)).as_bytes());
            text.extend_from_slice(format!("{},{rest}\n", dlkf_io::Shortest(t - 0.005)).as_bytes());
        }
    }
    let header = HEADER9;
    let a = dlkf()
        .args([
            "filter",
            "-i",
            "-",
            "-o",
            "-",
            "--skip-bad-rows",
            "--header",
            header,
        ])
        .write_stdin(text.clone())
        .assert()
        .success();
    let err = stderr(&a);
    let out = String::from_utf8(a.get_output().stdout.clone()).unwrap();
    // the 20 rows, each once, and the one out of order, all with an estimate
    assert_eq!(out.lines().count(), 1 + 21);
    assert!(out.lines().all(|l| !l.contains(",,,,,,")));
    let expected = [
        "dlkf: warning: <stdin>: line 1: column `gy`: expected 15 fields as in the header, found 2: row skipped (--skip-bad-rows; later ones are counted)",
        "dlkf: warning: <stdin>: line 16: the timestamp went back from 10.09 s to 0 s: taken as a new time base (the sender's clock restarted, or a row out of order): no time step across it (later ones are counted)",
        "dlkf: warning: <stdin>: skipped 6 row(s) that could not be read (first: <stdin>: line 1: column `gy`: expected 15 fields as in the header, found 2)",
        "dlkf: warning: the timestamps went back 2 time(s), each taken as a new time base (the sender's clock restarted, or a row out of order): no time step across it (first: <stdin>: line 16: the timestamp went back from 10.09 s to 0 s)",
    ];
    assert_eq!(err.lines().collect::<Vec<_>>(), expected, "{err}");
    // without the option the first bad line ends the command, with one line
    let a = dlkf()
        .args(["filter", "-i", "-", "-o", "-", "--header", header])
        .write_stdin(text)
        .assert()
        .failure();
    assert_eq!(
        stderr(&a).trim_end(),
        "dlkf: error: <stdin>: line 1: column `gy`: expected 15 fields as in the header, found 2"
    );
    // a stream of nothing but bad rows: the error says what was skipped
    let a = dlkf()
        .args([
            "filter",
            "-i",
            "-",
            "-o",
            "-",
            "--skip-bad-rows",
            "--header",
            "t,gx,gy,gz,ax,ay,az",
        ])
        .write_stdin(rest_rows(3))
        .assert()
        .failure();
    let err = stderr(&a);
    assert!(
        err.ends_with("dlkf: error: <stdin>: no row has an estimate (4 rows skipped as unreadable, first: <stdin>: line 1: expected 7 fields as in the header (the last `az`), found 15: 8 without a column): the filter never started, expected at least one accelerometer sample with a finite, non-zero reading\n"),
        "{err}"
    );
    // with --header, a byte-order mark before the first row is dropped as from a header line,
    // lone carriage returns between records are an error, and a first line of garbage holding a
    // carriage return is only a bad row
    let rows = rest_rows(5).split_once('\n').unwrap().1.to_string();
    dlkf()
        .args(["filter", "-i", "-", "-o", "-", "--header", HEADER9])
        .write_stdin(format!("\u{feff}{rows}"))
        .assert()
        .success();
    let a = dlkf()
        .args(["filter", "-i", "-", "-o", "-", "--header", HEADER9])
        .write_stdin(rows.replace('\n', "\r"))
        .assert()
        .failure();
    assert!(stderr(&a).contains("line 1: lines end with a carriage return alone"));
    let a = dlkf()
        .args([
            "filter",
            "-i",
            "-",
            "-o",
            "-",
            "--header",
            HEADER9,
            "--skip-bad-rows",
        ])
        .write_stdin(format!("garb\rage\n{rows}"))
        .assert()
        .success();
    assert!(stderr(&a).contains("skipped 1 row(s) that could not be read"));
}

/// On a live input the first skipped row is said at once, before any good row follows.
#[test]
fn a_live_stream_hears_of_a_skipped_row_at_once() {
    let mut live = Live::spawn(&["filter", "-i", "-", "-o", "-", "--skip-bad-rows"], true);
    let first = rest_rows(2);
    writeln!(live.stdin, "{first}garbage").unwrap();
    live.stdin.flush().unwrap();
    let line = live.next("a warning while the input is still open");
    assert_eq!(line, "dlkf: warning: <stdin>: line 4: column `gx`: expected 15 fields as in the header, found 1: row skipped (--skip-bad-rows; later ones are counted)");
    assert!(live.finish().0);
}

/// Timestamps in milliseconds read with `--time-unit ms` (exactly: 10 ms is the `f64` 0.01);
/// without it they are named as the mistake.
#[test]
fn timestamps_in_milliseconds_are_read_with_time_unit() {
    let (mut ms, mut seconds) = (format!("{HEADER9}\n"), format!("{HEADER9}\n"));
    for row in rest_rows(400).lines().skip(1) {
        let (t, rest) = row.split_once(',').unwrap();
        let t_ms = (t.parse::<f64>().unwrap() * 1e3).round();
        ms += &format!("{t_ms},{rest}\n");
        seconds += &format!("{},{rest}\n", dlkf_io::Shortest(t_ms / 1e3));
    }
    let dir = tempfile::tempdir().unwrap();
    let input = write(dir.path(), "ms.csv", &ms);
    let out = dir.path().join("o.csv");
    let a = filter(&input, &out)
        .args(["--time-unit", "ms"])
        .assert()
        .success();
    assert_eq!(stderr(&a), "");
    let s_out = std::fs::read_to_string(&out).unwrap();
    let (_, in_seconds) = filter_succeeds("s.csv", &seconds);
    assert!(s_out == in_seconds && s_out.contains("\n2.51,"));
    let (err, _) = filter_succeeds("ms.csv", &ms);
    assert!(
        err.contains("timestamps in milliseconds? (--time-unit ms)"),
        "{err}"
    );
    // the hint is relative to the unit given: microseconds read as milliseconds
    let us: String = ms
        .lines()
        .map(|l| match l.split_once(',') {
            Some((t, rest)) if t != "t" => format!("{},{rest}\n", t.parse::<f64>().unwrap() * 1e3),
            _ => format!("{l}\n"),
        })
        .collect();
    let read_as_ms = |name: &str, text: &str| {
        let input = write(dir.path(), name, text);
        stderr(
            &filter(&input, &out)
                .args(["--time-unit", "ms"])
                .assert()
                .success(),
        )
    };
    let err = read_as_ms("us.csv", &us);
    assert!(
        err.contains("timestamps in microseconds? (--time-unit us)"),
        "{err}"
    );
    // and the other way: seconds read as milliseconds give steps of 10 µs
    let err = read_as_ms("s.csv", &seconds);
    assert!(
        err.contains("s.csv: 399 of the 399 time steps are shorter than 20 µs, expected the steps of a sensor sampled at 50 kHz or slower: timestamps in seconds? (--time-unit s)"),
        "{err}"
    );
}

/// A gap in the timestamps is said: by default the filter starts again after it
/// (`max_time_step`), also when the gyro reading after it is a glitch; with that off, or above
/// the gap, it propagated across it with one gyro reading, which is said of any step above
/// 1.5 s. A gap before the filter started is not said (nothing was dropped or propagated); on a
/// live input the first gap, whatever its kind, is said at the next unit check.
#[test]
fn a_gap_in_the_timestamps_is_a_warning() {
    let with_gap = |gx: &str| {
        let mut text = format!("{HEADER9}\n");
        for (k, row) in rest_rows(300).lines().skip(1).enumerate() {
            let (t, rest) = row.split_once(',').unwrap();
            let t: f64 = t.parse::<f64>().unwrap() + if k >= 100 { 100.0 } else { 0.0 };
            let rest = match k {
                100 => format!("{gx},{}", rest.split_once(',').unwrap().1),
                _ => rest.to_string(),
            };
            text += &format!("{},{rest}\n", dlkf_io::Shortest(t));
        }
        text
    };
    let text = with_gap("0.001");
    let (err, _) = filter_succeeds("gap.csv", &text);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.contains("dlkf: warning: 1 gap(s) in the timestamps longer than 1.5 s (first: ")
            && err.contains("gap.csv: line 102: a gap of 100.0100 s after 0.99 s): at each, the filter dropped its estimate (the step is longer than max_time_step) and started again from the accelerometer (and magnetometer) readings after it"),
        "{err}"
    );
    let dir = tempfile::tempdir().unwrap();
    let input = write(dir.path(), "gap.csv", &text);
    for setting in ["max_time_step = false", "max_time_step = 200.0"] {
        let settings = write(dir.path(), "gap.toml", &format!("{setting}\n"));
        let a = filter(&input, dir.path().join("out.csv"))
            .arg("--settings")
            .arg(&settings)
            .assert()
            .success();
        let err = stderr(&a);
        assert!(
            err.contains("dlkf: warning: 1 gap(s) in the timestamps longer than 1.5 s (first: ")
                && err.contains("gap.csv: line 102: a gap of 100.0100 s after 0.99 s): at each, the orientation was propagated across it with the one gyro reading after it"),
            "{setting}: {err}"
        );
    }
    let (err, _) = filter_succeeds("glitch.csv", &with_gap("500"));
    assert!(
        err.contains("glitch.csv: line 102: a gap of 100.0100 s after 0.99 s): at each, the filter dropped its estimate")
            && !err.contains("rejected the gyro sample"),
        "{err}"
    );
    // no estimate before the gap: the first 100 rows' accelerometer reads zero
    let before_start: String = text
        .lines()
        .enumerate()
        .map(|(k, l)| match k {
            1..=100 => format!("{}\n", l.replace(",0.01,-0.02,-9.80665,", ",0,0,0,")),
            _ => format!("{l}\n"),
        })
        .collect();
    let (err, out) = filter_succeeds("late.csv", &before_start);
    assert!(!err.contains("gap"), "{err}");
    assert!(out.lines().nth(100).unwrap().contains(",,"), "{out}");
    // live, with a gap the filter propagates across (5 s, below max_time_step = 10) before one
    // it restarts at (20 s): the first is said first
    let mut live = format!("{HEADER9}\n");
    for (k, row) in rest_rows(300).lines().skip(1).enumerate() {
        let (t, rest) = row.split_once(',').unwrap();
        let shift = [(200, 25.0), (100, 5.0)].iter().find(|(at, _)| k >= *at);
        let t = t.parse::<f64>().unwrap() + shift.map_or(0.0, |s| s.1);
        live += &format!("{},{rest}\n", dlkf_io::Shortest(t));
    }
    let settings = write(dir.path(), "ten.toml", "max_time_step = 10.0\n");
    let a = dlkf()
        .args(["filter", "-i", "-", "-o", "-", "--settings"])
        .arg(&settings)
        .write_stdin(live)
        .assert()
        .success();
    let err = stderr(&a);
    assert!(
        err.starts_with("dlkf: warning: <stdin>: line 102: a gap of 5.0100 s after 0.99 s: the orientation was propagated"),
        "{err}"
    );
    assert!(
        err.contains("1 gap(s) in the timestamps longer than 10 s (first: <stdin>: line 202: a gap of 20.0100 s after 6.99 s): at each, the filter dropped its estimate"),
        "{err}"
    );
}

/// A garbled timestamp in a live stream (10.19, 20.2 for 10.2, 10.21): the step to it is a gap,
/// at which the filter starts again from that row's readings instead of turning by its gyro
/// reading over 10 s, and the step back is a new time base. With `max_time_step` off the same
/// row turns the estimate by 40°.
#[test]
fn a_garbled_timestamp_does_not_turn_the_estimate() {
    let mut text = String::new();
    for (k, row) in rest_rows(40).lines().skip(1).enumerate() {
        let (t, rest) = row.split_once(',').unwrap();
        let t: f64 = t.parse::<f64>().unwrap() + 10.0;
        text += &if k == 20 {
            // the garbled row (20.2 for 10.2), its gyro turning at 0.07 rad/s about x
            format!("20.2,0.07,{}\n", rest.split_once(',').unwrap().1)
        } else {
            format!("{},{rest}\n", dlkf_io::Shortest(t))
        };
    }
    let run = |settings: &[&str]| {
        let a = dlkf()
            .args(["filter", "-i", "-", "-o", "-", "--skip-bad-rows"])
            .args(["--header", HEADER9])
            .args(settings)
            .write_stdin(text.clone())
            .assert()
            .success();
        let out = String::from_utf8(a.get_output().stdout.clone()).unwrap();
        let worst_roll = out
            .lines()
            .skip(1)
            .map(|l| l.split(',').nth(5).unwrap().parse::<f64>().unwrap().abs())
            .fold(0.0, f64::max);
        (stderr(&a), worst_roll)
    };
    let (err, worst_roll) = run(&[]);
    assert!(worst_roll < 0.5, "roll {worst_roll}° off");
    assert!(
        err.contains("dlkf: warning: 1 gap(s) in the timestamps longer than 1.5 s (first: <stdin>: line 21: a gap of 10.0100 s after 10.19 s): at each, the filter dropped its estimate (the step is longer than max_time_step) and started again from the accelerometer (and magnetometer) readings after it")
            && err.contains("the timestamp went back from 20.2 s to 10.21 s"),
        "{err}"
    );
    let dir = tempfile::tempdir().unwrap();
    let off = write(dir.path(), "off.toml", "max_time_step = false\n");
    let (_, worst_roll) = run(&["--settings", off.to_str().unwrap()]);
    assert!(worst_roll > 30.0, "roll {worst_roll}° off");
}

/// On a live input a unit mistake is said while the stream is still open (a serial port's
/// stream never ends), and again, as an error, at its end.
#[test]
fn a_live_stream_hears_of_a_unit_mistake_before_it_ends() {
    let mut live = Live::spawn(&["filter", "--input", "-", "--output", "-"], true);
    // readings in g read as m/s²
    let in_g = rest_rows(300).replace(",-9.80665,", ",-1.0,");
    live.stdin.write_all(in_g.as_bytes()).unwrap();
    live.stdin.flush().unwrap();
    let line = live.next("a warning while the input is still open");
    assert!(
        line.starts_with("dlkf: warning: <stdin> (so far, 256 rows): the accelerometer's readings have a mean magnitude of")
            && line.ends_with("readings in g? (--accel-unit g)"),
        "{line}"
    );
    let (ok, end) = live.finish();
    assert!(
        !ok && end
            .concat()
            .starts_with("dlkf: error: <stdin>: the accelerometer's"),
        "{end:?}"
    );
}

#[test]
fn non_finite_rows_are_skipped_with_a_warning_or_rejected_with_strict() {
    let mut text = rest_rows(10);
    text = text.replacen("0.03,0.001", "0.03,nan", 1);
    let (err, output) = filter_succeeds("nan.csv", &text);
    assert!(
        err.contains("skipped 1 row(s) with NaN or infinite values (first: ")
            && err.contains("nan.csv: line 5: column `gx`: expected a finite number, found `nan`; use --strict to reject them)"),
        "{err}"
    );
    assert_eq!(output.lines().count(), 10);
    let msg = filter_fails("nan.csv", text.as_bytes(), &["--strict"]);
    assert!(
        msg.contains("line 5: column `gx`: expected a finite number, found `nan`"),
        "{msg}"
    );
}

#[test]
fn a_record_that_never_starts_the_filter_is_an_error_with_no_output() {
    // every accelerometer reading zero: no row can initialise the filter
    let zero = rest_rows(10).replace("0.01,-0.02,-9.80665", "0,0,0");
    let msg = filter_fails("zero.csv", zero.as_bytes(), &[]);
    assert!(
        msg.ends_with("zero.csv: no row has an estimate: the filter never started, expected at least one accelerometer sample with a finite, non-zero reading"),
        "{msg}"
    );
    // every row skipped for a NaN
    let nan = rest_rows(10).replace(",0.001,", ",nan,");
    let msg = filter_fails("nan.csv", nan.as_bytes(), &[]);
    assert!(
        msg.contains(
            "nan.csv: no row has an estimate (10 rows skipped for NaN or infinite values)"
        ),
        "{msg}"
    );
}

#[test]
fn a_saturated_gyro_is_named_in_a_warning() {
    // the pedestrian walk's ±450 °/s gyro range clips the foot's swing (on purpose)
    let dir = tempfile::tempdir().unwrap();
    let walk = dir.path().join("walk.csv");
    dlkf()
        .args(["sim", "--scenario", "pedestrian-walk", "-o"])
        .arg(&walk)
        .assert()
        .success();
    let a = filter(&walk, dir.path().join("o.csv")).assert().success();
    let err = stderr(&a);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.contains("walk.csv: column `gy`: 168 rows read exactly -7.853981633974483 rad/s, expected a gyro reading that varies: saturated?"),
        "{err}"
    );
}

#[test]
fn a_turn_the_gyro_missed_is_named_in_a_warning() {
    // 3 s level, then turned over about x (roll 180°) with the gyro reading nothing
    let mut input = rest_rows(300);
    for k in 300..900 {
        input.push_str(&format!(
            "{},0,0,0,0.01,0.02,9.80665,20.0,-0.1,-45.0,0,1,0,0,1\n",
            k as f64 * 0.01
        ));
    }
    let (err, out) = filter_succeeds("flip.csv", &input);
    assert_eq!(err.lines().count(), 1, "{err}");
    let prefix = "dlkf: warning: 1 row(s) started a stage again from their accelerometer or magnetometer reading, which lay on the far side of the estimate: the sensor turned without the gyro reporting it (saturated or lost? a wrong gyro axis, sign or unit?); the orientation jumps there (first: ";
    let line: usize = err
        .strip_prefix(prefix)
        .and_then(|rest| rest.trim_end().strip_suffix(')'))
        .and_then(|at| at.rsplit("flip.csv: line ").next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("{err}"));
    // within 4 s of the turn (the default's 2 s low-pass turns first, then a second of
    // measurements in the other hemisphere)
    assert!((302..702).contains(&line), "{err}");
    let last = out.lines().last().unwrap();
    let roll: f64 = last.split(',').nth(5).unwrap().parse().unwrap();
    let heading: f64 = last.split(',').nth(7).unwrap().parse().unwrap();
    // the field's 0.1 µT to the right puts the heading at −0.29° before and after the turn
    assert!(
        (roll.abs() - 180.0).abs() < 0.5 && heading.abs() < 1.0,
        "{last}"
    );
}

#[test]
fn a_gyro_sample_the_filter_refuses_is_reported_or_rejected_with_strict() {
    let text = rest_rows(10).replacen("0.03,0.001", "0.03,1e300", 1);
    let (err, _) = filter_succeeds("huge.csv", &text);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.contains("rejected the gyro sample of 1 row(s)")
            && err.contains("huge.csv: line 5: non-finite input, or one whose square overflows"),
        "{err}"
    );
    let msg = filter_fails("huge.csv", text.as_bytes(), &["--strict"]);
    assert!(
        msg.contains("huge.csv: line 5: the filter rejected the gyro sample (non-finite input"),
        "{msg}"
    );
}

/// A glitch (a gyro rate above `gyro_max_rate`, an acceleration above `accel_max_g`, a field
/// 1000 times above or below the usual) is skipped with one warning line each, or is an error
/// with `--strict`.
#[test]
fn glitches_are_reported_or_rejected_with_strict() {
    let mag_glitch = |rows: String| {
        rows.replacen(
            "0.07,0.001,-0.002,0.0005,0.01,-0.02,-9.80665,20.0,0.1,45.0",
            "0.07,0.001,-0.002,0.0005,0.01,-0.02,-9.80665,20.0,0.1,1e9",
            1,
        )
    };
    // and a field a millionth of the usual (the lower limit) on line 10
    let text = mag_glitch(rest_rows(10))
        .replacen(
            "0.08,0.001,-0.002,0.0005,0.01,-0.02,-9.80665,20.0,0.1,45.0",
            "0.08,0.001,-0.002,0.0005,0.01,-0.02,-9.80665,2e-5,0.0,4.5e-5",
            1,
        )
        .replacen("0.04,0.001", "0.04,500.0", 1)
        .replacen(
            "0.06,0.001,-0.002,0.0005,0.01,-0.02,-9.80665",
            "0.06,0.001,-0.002,0.0005,0.01,-0.02,-1e10",
            1,
        );
    let (err, _) = filter_succeeds("glitch.csv", &text);
    assert_eq!(err.lines().count(), 3, "{err}");
    assert!(
        err.contains(
            "2 magnetometer reading(s) outside mag_gate.glitch_ratio's limits were skipped as glitches (first: "
        ) && err.contains("glitch.csv: line 9; use --strict"),
        "{err}"
    );
    assert!(
        err.contains("rejected the gyro sample of 1 row(s)")
            && err.contains("glitch.csv: line 6: angular rate above the plausible range"),
        "{err}"
    );
    assert!(
        err.contains(
            "1 accelerometer reading(s) above accel_max_g were skipped as glitches (first: "
        ) && err.contains("glitch.csv: line 8; use --strict"),
        "{err}"
    );
    let msg = filter_fails("glitch.csv", text.as_bytes(), &["--strict"]);
    assert!(
        msg.contains("glitch.csv: line 6: the filter rejected the gyro sample (angular rate above the plausible range)"),
        "{msg}"
    );
    let msg = filter_fails(
        "glitch.csv",
        mag_glitch(rest_rows(10)).as_bytes(),
        &["--strict"],
    );
    assert!(
        msg.contains("glitch.csv: line 9: columns mx, my, mz: the magnetometer reading is outside mag_gate.glitch_ratio's limits, expected one within that factor of the field of the readings before it"),
        "{msg}"
    );
    let accel_only = rest_rows(10).replacen(
        "0.06,0.001,-0.002,0.0005,0.01,-0.02,-9.80665",
        "0.06,0.001,-0.002,0.0005,0.01,-0.02,-1e10",
        1,
    );
    let msg = filter_fails("glitch.csv", accel_only.as_bytes(), &["--strict"]);
    assert!(
        msg.contains("glitch.csv: line 8: columns ax, ay, az: the accelerometer reading is above accel_max_g, expected one a sensor can report"),
        "{msg}"
    );
}

/// A finite reading whose square overflows (1e200: beyond every glitch limit, but not a
/// comparison the filter can make) is a glitch too: it was dropped without a word.
#[test]
fn readings_too_large_for_the_filter_are_reported_or_rejected_with_strict() {
    let text = rest_rows(10)
        .replacen(
            "0.06,0.001,-0.002,0.0005,0.01,-0.02,-9.80665",
            "0.06,0.001,-0.002,0.0005,1e200,-0.02,-9.80665",
            1,
        )
        .replacen(",20.0,0.1,45.0", ",20.0,-1e155,45.0", 2);
    let (err, _) = filter_succeeds("large.csv", &text);
    assert_eq!(err.lines().count(), 2, "{err}");
    for (sensor, n, line) in [("accelerometer", 1, 8), ("magnetometer", 2, 2)] {
        assert!(
            err.contains(&format!("{n} {sensor} reading(s) too large for the filter (beyond about 1e154: the square overflows) were skipped as glitches (first: "))
                && err.contains(&format!("large.csv: line {line}; use --strict")),
            "{err}"
        );
    }
    let msg = filter_fails("large.csv", text.as_bytes(), &["--strict"]);
    assert!(
        msg.contains("large.csv: line 2: columns mx, my, mz: the magnetometer reading is too large for the filter (beyond about 1e154: the square overflows), expected one a sensor can report"),
        "{msg}"
    );
}

#[test]
fn measurement_updates_that_fail_numerically_are_reported() {
    let dir = tempfile::tempdir().unwrap();
    let a = dlkf()
        .args(["settings", "--print-paper"])
        .assert()
        .success();
    let paper = write(
        dir.path(),
        "paper.toml",
        &String::from_utf8_lossy(&a.get_output().stdout),
    );
    // valid numbers, but a magnetometer reading of 1e150: the paper's vector model's covariance
    // grows to ≈ 1e291 in one step, and the determinant of its innovation covariance overflows
    let rows = rest_rows(10).replace(",20.0,0.1,45.0,", ",1e150,0.1,45.0,");
    assert_eq!(rows.matches("1e150").count(), 10);
    let input = write(dir.path(), "huge.csv", &rows);
    let out = dir.path().join("o.csv");
    let a = filter(&input, &out)
        .arg("--settings")
        .arg(&paper)
        .assert()
        .success();
    let err = stderr(&a);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.contains("update of 9 row(s) failed numerically")
            && err.contains("(first: ")
            && err.contains("huge.csv: line 3)"),
        "{err}"
    );
    // the rows are still written, with the magnetometer marked unused after the first
    let text = std::fs::read_to_string(&out).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let column = header.iter().position(|c| *c == "mag_used").unwrap();
    let mag_used: Vec<&str> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(column).unwrap())
        .collect();
    assert_eq!(mag_used, ["1", "0", "0", "0", "0", "0", "0", "0", "0", "0"]);
}

#[test]
fn command_line_errors_are_one_line() {
    // without a command: the help (the list of commands), with a usage-error status
    let a = dlkf().assert().failure().code(2);
    let err = stderr(&a);
    assert!(err.contains("Commands:") && err.contains("filter"), "{err}");
    for args in [
        &["filter"][..],
        &["filter", "-i", "a", "-o", "b", "--gyro-unit", "rpm"],
    ] {
        let a = dlkf().args(args).assert().failure().code(2);
        let err = stderr(&a);
        assert_eq!(err.lines().count(), 1, "{args:?}: {err}");
        assert!(err.starts_with("dlkf: error: "), "{err}");
    }
}

#[test]
fn values_out_of_range_and_conflicting_options_are_usage_errors() {
    let dir = tempfile::tempdir().unwrap();
    let input = write(dir.path(), "rest.csv", &rest_rows(20));
    let est = dir.path().join("est.csv");
    let cases: [&[&OsStr]; 7] = [
        &[
            "eval".as_ref(),
            "--estimate".as_ref(),
            "-".as_ref(),
            "--truth".as_ref(),
            "-".as_ref(),
        ],
        &["--declination".as_ref(), "nan".as_ref()],
        &["--declination".as_ref(), "1e308".as_ref()],
        &[
            "eval".as_ref(),
            "--estimate".as_ref(),
            input.as_os_str(),
            "--estimate".as_ref(),
            input.as_os_str(),
            "--truth".as_ref(),
            input.as_os_str(),
        ],
        &[
            "noise".as_ref(),
            "--input".as_ref(),
            input.as_os_str(),
            "--rate".as_ref(),
            "0".as_ref(),
        ],
        &[
            "calib".as_ref(),
            "gyro".as_ref(),
            "--input".as_ref(),
            input.as_os_str(),
            "--model".as_ref(),
            "ellipsoid".as_ref(),
        ],
        &[
            "calib".as_ref(),
            "gyro".as_ref(),
            "--input".as_ref(),
            input.as_os_str(),
            "--output".as_ref(),
            "-".as_ref(),
        ],
    ];
    for args in cases {
        let mut c = if args[0] == "--declination" {
            filter(&input, &est)
        } else {
            dlkf()
        };
        let a = c.args(args).assert().failure().code(2);
        let err = stderr(&a);
        assert_eq!(err.lines().count(), 1, "{args:?}: {err}");
        assert!(err.trim_end().ends_with("(see --help)"), "{args:?}: {err}");
    }
    assert_eq!(entries(dir.path()), vec!["rest.csv".to_string()]);
}

#[cfg(target_os = "linux")]
#[test]
fn a_full_standard_output_is_an_error_and_a_closed_reader_is_not() {
    let dir = tempfile::tempdir().unwrap();
    let input = write(dir.path(), "rest.csv", &rest_rows(20));
    let full = std::fs::OpenOptions::new()
        .write(true)
        .open("/dev/full")
        .unwrap();
    let out = std::process::Command::new(assert_cmd::cargo::cargo_bin("dlkf"))
        .args(["eval", "--json", "--estimate"])
        .arg(&input)
        .arg("--truth")
        .arg(&input)
        .stdout(full)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert_eq!(
        String::from_utf8_lossy(&out.stderr).trim_end(),
        "dlkf: error: writing standard output: No space left on device (os error 28)"
    );
    // `| head` that has already gone: not an error
    let mut child = std::process::Command::new(assert_cmd::cargo::cargo_bin("dlkf"))
        .args(["settings", "--print-default"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        out.stderr.is_empty(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn sim_never_writes_over_its_scenario_and_refuses_non_finite_readings() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = dir.path().join("s.toml");
    let text = "name = \"x\"\nsample_rate_hz = 100\nduration_s = 1\n[motion]\ntype = \"tracks\"\n\
                [motion.attitude_deg]\ntype = \"functions\"\n\
                x = [{ type = \"sine\", amplitude = 1e308, frequency_hz = 1e308 }]\n";
    std::fs::write(&scenario, text).unwrap();
    let a = dlkf()
        .args(["sim", "--scenario"])
        .arg(&scenario)
        .arg("-o")
        .arg(&scenario)
        .assert()
        .failure();
    assert!(stderr(&a).contains("is the input file"), "{}", stderr(&a));
    assert_eq!(std::fs::read_to_string(&scenario).unwrap(), text);
    let out = dir.path().join("out.csv");
    let a = dlkf()
        .args(["sim", "--scenario"])
        .arg(&scenario)
        .arg("-o")
        .arg(&out)
        .assert()
        .failure();
    let err = stderr(&a);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.starts_with(&format!("dlkf: error: {}: the ", scenario.display()))
            && err.contains("of row 1 (t = 0 s) is not finite"),
        "{err}"
    );
    assert_eq!(entries(dir.path()), vec!["s.toml".to_string()]);
}

#[test]
fn noise_leaves_no_plot_when_its_settings_cannot_be_written() {
    let dir = tempfile::tempdir().unwrap();
    let mut text = String::from("t,gx\n");
    for k in 0..4096 {
        // a deterministic, noise-like sequence (no generator needed)
        text.push_str(&format!(
            "{},{}\n",
            k as f64 * 0.01,
            ((k * 7919) % 211) as f64 * 1e-4
        ));
    }
    let input = write(dir.path(), "static.csv", &text);
    let plot = dir.path().join("a.svg");
    let a = dlkf()
        .args(["noise", "--model", "wn", "--input"])
        .arg(&input)
        .arg("--plot")
        .arg(&plot)
        .arg("--settings-out")
        .arg(dir.path().join("no-such-dir").join("n.toml"))
        .assert()
        .failure();
    assert!(stderr(&a).contains("cannot write output"), "{}", stderr(&a));
    assert_eq!(entries(dir.path()), vec!["static.csv".to_string()]);
}

/// `t,gx,wx` at 100 Hz: white noise of σ ≈ 2e-3 and 1 from a linear congruential generator,
/// with `gap` s added to `t` from row `n/2` on.
fn white_rows(n: usize, gap: f64) -> String {
    let mut state = 1u64;
    let mut uniform = || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((state >> 11) as f64 / 9007199254740992.0 - 0.5) * 12f64.sqrt()
    };
    let mut s = String::from("t,gx,wx\n");
    for k in 0..n {
        let t = k as f64 * 0.01 + if k >= n / 2 { gap } else { 0.0 };
        s.push_str(&format!("{t},{},{}\n", 2e-3 * uniform(), uniform()));
    }
    s
}

/// One error line, and no settings file.
fn noise_fails(dir: &Path, args: &[&str]) -> String {
    let out = dir.join("s.toml");
    let a = dlkf()
        .arg("noise")
        .args(args)
        .arg("--settings-out")
        .arg(&out)
        .assert()
        .failure()
        .code(1);
    let err = stderr(&a);
    assert_eq!(err.lines().count(), 1, "{args:?}: {err}");
    assert!(err.starts_with("dlkf: error: "), "{err}");
    assert!(!out.exists());
    err
}

#[test]
fn noise_refuses_a_gap_and_settings_it_cannot_derive() {
    let dir = tempfile::tempdir().unwrap();
    // a slower accelerometer (dlkf sim's multi-rate rows): the empty field says what to do
    let slow = write(
        dir.path(),
        "slow.csv",
        "t,gx,gy,gz,ax,ay,az\n0,0.001,0,0,0,0,-9.8\n0.01,0.002,0,0,,,\n",
    );
    let err = noise_fails(dir.path(), &["--input", slow.to_str().unwrap()]);
    assert!(
        err.contains("slow.csv: line 3: column `ax`: expected a number, found an empty field (a sensor sampled more slowly than the others? analyse its columns apart, e.g. --columns gx,gy,gz)"),
        "{err}"
    );
    let gap = write(dir.path(), "gap.csv", &white_rows(20_000, 3600.0));
    let gap = gap.to_str().unwrap();
    let err = noise_fails(
        dir.path(),
        &["--input", gap, "--model", "wn", "--columns", "gx"],
    );
    assert!(
        err.contains("gap.csv: line 10002: column `t`: time step 3600.01 s, expected 0.05 … 1.95 times the median step 0.01 s"),
        "{err}"
    );
    // --rate takes the samples as contiguous
    let out = dir.path().join("s.toml");
    dlkf()
        .args([
            "noise",
            "--model",
            "wn",
            "--columns",
            "gx",
            "--rate",
            "100",
            "--input",
            gap,
        ])
        .arg("--settings-out")
        .arg(&out)
        .assert()
        .success();
    std::fs::remove_file(&out).unwrap();
    let white = write(dir.path(), "white.csv", &white_rows(20_000, 0.0));
    let white = white.to_str().unwrap();
    let err = noise_fails(dir.path(), &["--input", white, "--columns", "wx"]);
    assert!(
        err.contains("white.csv: --settings-out: none of the analysed columns (wx)"),
        "{err}"
    );
    assert!(
        err.ends_with("so nothing could be derived for the settings file\n"),
        "{err}"
    );
    let err = noise_fails(
        dir.path(),
        &["--input", white, "--columns", "gx", "--model", "wn+gm"],
    );
    assert!(
        err.contains("white.csv: column `gx`: the white-noise variance "),
        "{err}"
    );
    assert!(
        err.contains(" of model wn+ar1 is poorly determined ("),
        "{err}"
    );
}

#[test]
fn a_filter_that_never_has_a_heading_says_so() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o.csv");
    let zero_mag = rest_rows(10).replace(",20.0,0.1,45.0,", ",0,0,0,");
    let input = write(dir.path(), "nomag.csv", &zero_mag);
    let a = filter(&input, &out).assert().success();
    assert!(
        stderr(&a).contains("no row has a heading"),
        "{}",
        stderr(&a)
    );
    let a = filter(&input, &out).arg("--no-mag").assert().success();
    assert!(stderr(&a).is_empty(), "{}", stderr(&a));
}

#[test]
fn a_gz_output_is_compressed_and_reads_back() {
    let dir = tempfile::tempdir().unwrap();
    let input = write(dir.path(), "rest.csv", &rest_rows(200));
    let out = dir.path().join("est.csv.gz");
    filter(&input, &out).assert().success();
    assert_eq!(&std::fs::read(&out).unwrap()[..2], &[0x1f, 0x8b]);
    let a = dlkf()
        .args(["eval", "--json", "--estimate"])
        .arg(&out)
        .arg("--truth")
        .arg(&input)
        .assert()
        .success();
    let json = String::from_utf8(a.get_output().stdout.clone()).unwrap();
    assert!(json.contains("\"files\":1,\"samples\":200,"), "{json}");
}

#[test]
fn a_failed_reproduce_leaves_no_directory_it_created() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("data");
    std::fs::create_dir(&data).unwrap();
    let shipped = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("data/broad/07_undisturbed_fast_rotation_B.csv.gz");
    let bytes = std::fs::read(shipped).unwrap();
    std::fs::write(data.join("07_cut.csv.gz"), &bytes[..bytes.len() / 2]).unwrap();
    let out = dir.path().join("new").join("sub");
    let a = dlkf()
        .args(["reproduce", "--quick", "--out"])
        .arg(&out)
        .arg("--data")
        .arg(&data)
        .assert()
        .failure();
    assert!(stderr(&a).contains("07_cut.csv.gz"), "{}", stderr(&a));
    assert_eq!(entries(dir.path()), vec!["data".to_string()]);
}

#[test]
fn missing_column() {
    let msg = filter_fails("m.csv", b"t,gx,gy,ax,ay,az\n0,0,0,0,0,-9.8\n", &[]);
    assert!(msg.contains("m.csv: line 1: column `gz`: missing"), "{msg}");
}

#[test]
fn non_numeric_field() {
    let text = rest_rows(3).replacen("0.01,0.001", "0.01,abc", 1);
    let msg = filter_fails("n.csv", text.as_bytes(), &[]);
    assert!(
        msg.contains("n.csv: line 3: column `gx`: expected a number, found `abc`"),
        "{msg}"
    );
}

#[test]
fn non_monotonic_and_duplicate_timestamps() {
    let text = rest_rows(4).replacen("\n0.02,", "\n0.005,", 1);
    let msg = filter_fails("back.csv", text.as_bytes(), &[]);
    assert!(
        msg.contains("back.csv: line 4: column `t`: timestamp 0.005 s goes backwards"),
        "{msg}"
    );
    let text = rest_rows(4).replacen("\n0.02,", "\n0.01,", 1);
    let msg = filter_fails("dup.csv", text.as_bytes(), &[]);
    assert!(
        msg.contains("dup.csv: line 4: column `t`: duplicate timestamp 0.01 s"),
        "{msg}"
    );
}

#[test]
fn empty_and_header_only_files() {
    let msg = filter_fails("empty.csv", b"", &[]);
    assert!(
        msg.contains("empty.csv: empty file, expected a header line"),
        "{msg}"
    );
    let msg = filter_fails("header.csv", format!("{HEADER9}\n").as_bytes(), &[]);
    assert!(
        msg.contains("header.csv: line 1: no data lines, expected at least one line"),
        "{msg}"
    );
}

#[test]
fn file_that_stops_mid_line() {
    let mut text = rest_rows(3);
    text.push_str("0.03,0.001,-0.002");
    let msg = filter_fails("cut.csv", text.as_bytes(), &[]);
    assert!(
        msg.contains("cut.csv: line 5: column `gy`: file ends in the middle of a line, expected 15 fields, found 3"),
        "{msg}"
    );
}

#[test]
fn partially_empty_magnetometer() {
    let text = rest_rows(3).replacen("20.0,0.1,45.0", "20.0,,45.0", 1);
    let msg = filter_fails("pm.csv", text.as_bytes(), &[]);
    assert!(
        msg.contains("pm.csv: line 2: column `my`: empty, expected all three magnetometer fields"),
        "{msg}"
    );
}

#[test]
fn corrupt_gzip() {
    let good = gzip_stored(rest_rows(200).as_bytes());
    let mut bad_crc = good.clone();
    let n = bad_crc.len();
    bad_crc[n - 6] ^= 0x55;
    // a flipped byte in the data (stored uncompressed) makes a row unreadable long before the
    // checksum at the end shows the corruption: still reported as corrupt gzip
    let mut bad_data = good.clone();
    let at = n / 2 + good[n / 2..].iter().position(|&b| b == b',').unwrap();
    bad_data[at] = b';';
    for data in [good[..n / 2].to_vec(), bad_crc, bad_data.clone()] {
        let msg = filter_fails("bad.csv.gz", &data, &[]);
        assert!(
            msg.contains("bad.csv.gz: line ") && msg.contains("corrupt or truncated gzip data"),
            "{msg}"
        );
    }
    // skipping bad rows, the corruption (found at the checksum after the last line) is
    // reported with the rows skipped before it
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("bad.csv.gz");
    std::fs::write(&input, &bad_data).unwrap();
    let a = filter(&input, "-")
        .arg("--skip-bad-rows")
        .assert()
        .failure();
    let err = stderr(&a);
    let line = err.lines().last().unwrap();
    assert!(
        line.contains("corrupt or truncated gzip data")
            && line.contains("found at the end of the data; 1 row(s) before it were skipped as unreadable (some may be its garbage), the first at line "),
        "{err}"
    );
}

#[test]
fn unwritable_output() {
    let dir = tempfile::tempdir().unwrap();
    let input = write(dir.path(), "rest.csv", &rest_rows(3));
    let out = dir.path().join("no-such-dir").join("out.csv");
    let a = filter(&input, &out).assert().failure();
    let err = stderr(&a);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.contains("no-such-dir/out.csv: cannot write output"),
        "{err}"
    );
}

#[test]
fn the_input_file_is_never_the_output() {
    let dir = tempfile::tempdir().unwrap();
    let text = rest_rows(3);
    let input = write(dir.path(), "rest.csv", &text);
    let same = dir.path().join(".").join("rest.csv");
    let a = filter(&input, &same).assert().failure();
    let err = stderr(&a);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.contains("is the input file"), "{err}");
    assert_eq!(std::fs::read_to_string(&input).unwrap(), text);
    // nor the settings or calibration file it reads
    let settings = write(dir.path(), "s.toml", "frame = \"ned\"\n");
    for flag in ["--settings", "--calib"] {
        let a = filter(&input, &settings)
            .arg(flag)
            .arg(&settings)
            .assert()
            .failure();
        let err = stderr(&a);
        assert!(err.contains("is the input file"), "{flag}: {err}");
    }
    assert_eq!(
        std::fs::read_to_string(&settings).unwrap(),
        "frame = \"ned\"\n"
    );
    assert_eq!(
        entries(dir.path()),
        vec!["rest.csv".to_string(), "s.toml".to_string()]
    );
}

/// A settings, calibration or scenario file above 1 MiB, or a device that never ends, is one
/// error line; `--settings /dev/zero` used to be read until the OOM killer ended it.
#[test]
fn an_endless_or_huge_settings_file_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let input = write(dir.path(), "rest.csv", &rest_rows(3));
    let huge = write(dir.path(), "huge.toml", &"# padding\n".repeat(120_000));
    // two-byte characters across the limit: still "too large", not "invalid UTF-8"
    let wide = write(
        dir.path(),
        "wide.toml",
        &format!("# {}\n", "é".repeat(600_000)),
    );
    let zero = std::path::Path::new("/dev/zero");
    let sources = [
        Some(huge.as_path()),
        Some(wide.as_path()),
        zero.exists().then_some(zero),
    ];
    for source in sources.into_iter().flatten() {
        for flag in ["--settings", "--calib"] {
            let a = filter(&input, dir.path().join("out.csv"))
                .arg(flag)
                .arg(source)
                .assert()
                .failure();
            let err = stderr(&a);
            assert_eq!(err.lines().count(), 1, "{err}");
            assert!(err.contains("larger than 1 MiB"), "{flag}: {err}");
        }
        let a = dlkf()
            .args(["sim", "--scenario"])
            .arg(source)
            .arg("--output")
            .arg(dir.path().join("sim.csv"))
            .assert()
            .failure();
        let err = stderr(&a);
        assert!(err.contains("larger than 1 MiB"), "sim: {err}");
    }
    assert_eq!(
        entries(dir.path()),
        vec![
            "huge.toml".to_string(),
            "rest.csv".to_string(),
            "wide.toml".to_string()
        ]
    );
}

#[cfg(unix)]
#[test]
fn a_pipe_is_not_replaced_by_the_output() {
    use std::os::unix::fs::FileTypeExt;
    let dir = tempfile::tempdir().unwrap();
    let input = write(dir.path(), "rest.csv", &rest_rows(3));
    let fifo = dir.path().join("fifo.csv");
    let made = std::process::Command::new("mkfifo").arg(&fifo).status();
    if !made.is_ok_and(|s| s.success()) {
        eprintln!("skipped: mkfifo is not available");
        return;
    }
    let a = filter(&input, &fifo).assert().failure();
    let err = stderr(&a);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.contains("fifo.csv: cannot write output: is not a regular file"),
        "{err}"
    );
    let kind = std::fs::symlink_metadata(&fifo).unwrap().file_type();
    assert!(kind.is_fifo());
}

#[cfg(unix)]
#[test]
fn ctrl_c_leaves_neither_output_nor_temporary_file() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out.csv");
    let mut child = std::process::Command::new(assert_cmd::cargo::cargo_bin("dlkf"))
        .args(["filter", "--input", "-", "--output"])
        .arg(&out)
        .stdin(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut stdin = child.stdin.take().unwrap();
    stdin.write_all(rest_rows(5).as_bytes()).unwrap();
    stdin.flush().unwrap();
    // the temporary file appears once the header has been read
    let deadline = std::time::Instant::now() + Duration::from_secs(10);
    while entries(dir.path()).is_empty() && std::time::Instant::now() < deadline {
        std::thread::sleep(Duration::from_millis(10));
    }
    assert_eq!(entries(dir.path()).len(), 1, "{:?}", entries(dir.path()));
    let killed = std::process::Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status();
    if !killed.is_ok_and(|s| s.success()) {
        eprintln!("skipped: kill is not available");
        let _ = child.kill();
        let _ = child.wait();
        return;
    }
    let status = child.wait().unwrap();
    drop(stdin);
    // it dies of the signal, as without a handler (so a shell loop around it stops too)
    use std::os::unix::process::ExitStatusExt;
    assert_eq!(status.signal(), Some(2), "{status:?}");
    assert!(entries(dir.path()).is_empty(), "{:?}", entries(dir.path()));
}

#[test]
fn failure_midway_keeps_the_previous_output() {
    let dir = tempfile::tempdir().unwrap();
    let text = rest_rows(50).replacen("\n0.3,", "\n0.3x,", 1);
    let input = write(dir.path(), "mid.csv", &text);
    let out = write(dir.path(), "out.csv", "previous contents\n");
    filter(&input, &out).assert().failure();
    assert_eq!(
        std::fs::read_to_string(&out).unwrap(),
        "previous contents\n"
    );
    assert_eq!(
        entries(dir.path()),
        vec!["mid.csv".to_string(), "out.csv".to_string()]
    );
}

#[test]
fn calibration_file_is_applied_and_a_singular_one_refused() {
    let dir = tempfile::tempdir().unwrap();
    let input = write(dir.path(), "rest.csv", &rest_rows(200));
    let cal = write(
        dir.path(),
        "cal.toml",
        "field_norm = 49.25\ndip = 1.15\n[accel]\nmatrix = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]\noffset = [0.01, -0.02, 0.0]\n[gyro]\nmatrix = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]\noffset = [0.001, -0.002, 0.0005]\n",
    );
    let out = dir.path().join("o.csv");
    filter(&input, &out)
        .arg("--calib")
        .arg(&cal)
        .assert()
        .success();
    // With the accelerometer and gyro offsets removed the sensor is exactly level and still:
    // roll and pitch ≈ 0 (uncalibrated: about 0.06° and −0.11°).
    let text = std::fs::read_to_string(&out).unwrap();
    let last: Vec<&str> = text.lines().last().unwrap().split(',').collect();
    let (roll, pitch): (f64, f64) = (last[5].parse().unwrap(), last[6].parse().unwrap());
    assert!(roll.abs() < 0.01 && pitch.abs() < 0.01, "{roll} {pitch}");
    let bad = write(
        dir.path(),
        "bad.toml",
        "[mag]\nmatrix = [[0.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]\noffset = [0.0, 0.0, 0.0]\n",
    );
    let a = filter(&input, dir.path().join("o2.csv"))
        .arg("--calib")
        .arg(&bad)
        .assert()
        .failure();
    let err = stderr(&a);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.contains("bad.toml") && err.contains("singular"),
        "{err}"
    );
    assert!(!dir.path().join("o2.csv").exists());
}

/// A calibration file whose `[mag]` matrix mirrors the axes (z reversed) is read by `filter
/// --calib` and by `calib --output` (which merges into it) with one warning naming the file and
/// the section; the filter runs.
#[test]
fn a_mirroring_calibration_is_a_warning() {
    let dir = tempfile::tempdir().unwrap();
    let input = write(dir.path(), "rest.csv", &rest_rows(300));
    let cal = write(
        dir.path(),
        "cal.toml",
        "[mag]\nmatrix = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]]\noffset = [0.0, 0.0, 0.0]\n",
    );
    let warning = "cal.toml: [mag]: determinant -1.0000: this matrix mirrors the axes; if it is not a deliberate axis correction the columns are wrong";
    let a = filter(&input, dir.path().join("o.csv"))
        .arg("--calib")
        .arg(&cal)
        .assert()
        .success();
    let err = stderr(&a);
    assert_eq!(err.matches("mirrors the axes").count(), 1, "{err}");
    assert!(err.contains(warning), "{err}");
    let a = dlkf()
        .args(["calib", "gyro", "--input"])
        .arg(&input)
        .arg("--output")
        .arg(&cal)
        .assert()
        .success();
    let err = stderr(&a);
    assert_eq!(err.matches("mirrors the axes").count(), 1, "{err}");
    assert!(err.contains(warning), "{err}");
    // `calib mag` replaces the [mag] section: what it held does not matter (this record has no
    // ellipsoid to fit, so the run fails, but only after reading the file)
    let a = dlkf()
        .args(["calib", "mag", "--input"])
        .arg(&input)
        .arg("--output")
        .arg(&cal)
        .assert()
        .failure();
    let err = stderr(&a);
    assert!(!err.contains("mirrors the axes"), "{err}");
}

/// A level sensor at rest for `rest` rows, then rolling at 0.5 rad/s for `rolling` rows, at
/// 100 Hz (FRD body, NED), with the gyro scaled by `gyro_scale` and the accelerometer by
/// `accel_scale` (a unit mistake), and a gyro bias of 0.01 rad/s on x (before the scaling).
fn rest_then_rolling(rest: usize, rolling: usize, gyro_scale: f64, accel_scale: f64) -> String {
    let mut s = String::from("t,gx,gy,gz,ax,ay,az\n");
    for k in 0..rest + rolling {
        let (rate, roll) = if k < rest {
            (0.0, 0.0)
        } else {
            (0.5, 0.5 * (k - rest) as f64 * 0.01)
        };
        let g = 9.80665 * accel_scale;
        s.push_str(&format!(
            "{},{},0,0,0,{},{}\n",
            k as f64 * 0.01,
            (rate + 0.01) * gyro_scale,
            -g * roll.sin(),
            -g * roll.cos()
        ));
    }
    s
}

/// An accelerometer in g read as m/s² is an error naming the unit option, with no output; a
/// gyro in °/s read as rad/s, or with its x and y columns swapped, a warning naming the
/// correction; all are silent in the right units.
#[test]
fn unit_mistakes_are_found_by_filter() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o.csv");
    let in_g = write(
        dir.path(),
        "g.csv",
        &rest_then_rolling(0, 800, 1.0, 1.0 / 9.80665),
    );
    let a = filter(&in_g, &out).assert().failure();
    let err = stderr(&a);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.contains("g.csv: the accelerometer's readings have a mean magnitude of 1.0000 m/s²")
            && err.trim_end().ends_with("readings in g? (--accel-unit g)"),
        "{err}"
    );
    assert!(!out.exists());
    let a = filter(&in_g, &out)
        .args(["--accel-unit", "g"])
        .assert()
        .success();
    assert!(stderr(&a).is_empty(), "{}", stderr(&a));

    let degrees = 180.0 / std::f64::consts::PI;
    let in_deg = write(
        dir.path(),
        "deg.csv",
        &rest_then_rolling(0, 800, degrees, 1.0),
    );
    let a = filter(&in_deg, &out).assert().success();
    let err = stderr(&a);
    assert!(
        err.starts_with("dlkf: warning: ") && err.contains("(--gyro-unit deg/s)"),
        "{err}"
    );
    let a = filter(&in_deg, &out)
        .args(["--gyro-unit", "deg/s"])
        .assert()
        .success();
    assert!(stderr(&a).is_empty(), "{}", stderr(&a));

    // the gyro's x and y columns swapped: the warning names the swap back
    let right = write(
        dir.path(),
        "right.csv",
        &rest_then_rolling(0, 800, 1.0, 1.0),
    );
    let a = filter(&right, &out)
        .args(["--columns", "gx=gy,gy=gx"])
        .assert()
        .success();
    let err = stderr(&a);
    assert!(
        err.starts_with("dlkf: warning: ")
            && err.contains("the gyro's columns read as (gx, gy, gz) = (gy, gx, gz)")
            && err.contains("check the column order and signs"),
        "{err}"
    );
    let a = filter(&right, &out).assert().success();
    assert!(stderr(&a).is_empty(), "{}", stderr(&a));
}

/// A magnetometer in other axes than the gyro's, and a gyro in other axes than the other two
/// on a trial too little tilted for the accelerometer's readings to show it, are warnings from
/// the magnetometer's readings, naming the correction (docs/cli.md, "Units", has the first
/// message); the trials as they are show nothing (BROAD trials 07 and 14, CC BY 4.0:
/// crates/dlkf-cli/data/broad/README.md).
#[test]
fn a_magnetometer_in_other_axes_is_a_warning() {
    let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/broad");
    let fast = data.join("07_undisturbed_fast_rotation_B.csv.gz");
    let slow = data.join("14_undisturbed_slow_translation_with_breaks_B.csv.gz");
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o.csv");
    for trial in [&fast, &slow] {
        let a = filter(trial, &out).assert().success();
        assert!(stderr(&a).is_empty(), "{}", stderr(&a));
    }
    let a = filter(&fast, &out)
        .args(["--columns", "mx=my,my=mx"])
        .assert()
        .success();
    let err = stderr(&a);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.starts_with("dlkf: warning: ")
            && err.contains("07_undisturbed_fast_rotation_B.csv.gz: the gyro does not turn the magnetometer's readings with the sensor (a fixed field and offset explain 0.35 of their scatter as given, with a gyro bias, 0.91 read otherwise, expected near 1): the magnetometer's columns read as (mx, my, mz) = (my, mx, mz)? (the three sensors must use one right-handed body frame")
            // the trial tilts: the accelerometer's readings rule out the gyro
            && !err.contains("or the gyro is the sensor in other axes"),
        "{err}"
    );
    let a = filter(&slow, &out)
        .args(["--columns", "gx=gy,gy=gx"])
        .assert()
        .success();
    let err = stderr(&a);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.contains("the gyro does not turn the magnetometer's readings")
            && err.contains(": the gyro's columns read as (gx, gy, gz) = (gy, gx, gz)?"),
        "{err}"
    );
}

/// calib reads the units filter reads: the accelerometer's calibration refuses readings in g
/// read as m/s², and the gyro's bias is found from readings in °/s with `--gyro-unit deg/s`
/// (and warned about without).
#[test]
fn unit_mistakes_are_found_by_calib() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("cal.toml");
    let in_g = write(
        dir.path(),
        "g.csv",
        &rest_then_rolling(800, 0, 1.0, 1.0 / 9.80665),
    );
    let a = dlkf()
        .args(["calib", "accel", "--input"])
        .arg(&in_g)
        .arg("--output")
        .arg(&out)
        .assert()
        .failure();
    let err = stderr(&a);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.contains("(--accel-unit g)"), "{err}");
    assert!(!out.exists());

    let degrees = 180.0 / std::f64::consts::PI;
    let in_deg = write(
        dir.path(),
        "deg.csv",
        &rest_then_rolling(400, 800, degrees, 1.0),
    );
    let a = dlkf()
        .args(["calib", "gyro", "--input"])
        .arg(&in_deg)
        .assert()
        .success();
    assert!(stderr(&a).contains("(--gyro-unit deg/s)"), "{}", stderr(&a));
    let a = dlkf()
        .args(["calib", "gyro", "--gyro-unit", "deg/s", "--input"])
        .arg(&in_deg)
        .arg("--output")
        .arg(&out)
        .assert()
        .success();
    assert!(!stderr(&a).contains("gyro-unit"), "{}", stderr(&a));
    let cal: toml::Value = toml::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    let bias = cal["gyro"]["offset"][0].as_float().unwrap();
    assert!((bias - 0.01).abs() < 1e-9, "{cal}");
}

/// Rows of the estimate without a quaternion where the truth has one are left out of the RMSE
/// with a warning that counts them (a filter that stopped half-way must not look better).
#[test]
fn eval_warns_about_rows_without_an_estimate() {
    let dir = tempfile::tempdir().unwrap();
    let truth = write(
        dir.path(),
        "truth.csv",
        "t,qw,qx,qy,qz\n0,1,0,0,0\n1,1,0,0,0\n2,1,0,0,0\n",
    );
    let est = write(
        dir.path(),
        "est.csv",
        "t,qw,qx,qy,qz\n0,1,0,0,0\n1,,,,\n2,nan,0,0,0\n",
    );
    let eval = |est: &Path| {
        let a = dlkf()
            .args(["eval", "--json", "--estimate"])
            .arg(est)
            .arg("--truth")
            .arg(&truth)
            .assert()
            .success();
        let json: serde_json::Value = serde_json::from_slice(&a.get_output().stdout).unwrap();
        (stderr(&a), json)
    };
    let (err, json) = eval(&est);
    assert!(
        err.trim_end().ends_with("est.csv: 2 of the 3 rows with a truth have no estimate (an empty or NaN quaternion, or no row at their time) and are left out of its RMSE"),
        "{err}"
    );
    assert_eq!(json["per_file"][0]["unestimated"], 2);
    assert_eq!(json["samples"], 1);
    // joined on time, the truth's rows with no estimate row at their time count too (an
    // estimate of the first row only, or with timestamps rounded, was scored silently)
    let short = write(dir.path(), "short.csv", "t,qw,qx,qy,qz\n0,1,0,0,0\n");
    let (err, json) = eval(&short);
    assert!(
        err.contains("short.csv: 2 of the 3 rows with a truth have no estimate"),
        "{err}"
    );
    assert_eq!(json["per_file"][0]["unestimated"], 2);
}

/// eval warns when its yaw and heading errors mean nothing (a tilt-only estimate, whose yaw is
/// 0 in NED), when estimate and truth are in different frames (inclination above 90°) and when
/// a quaternion is far from unit norm.
#[test]
fn eval_warns_about_a_tilt_only_estimate_and_different_frames() {
    let dir = tempfile::tempdir().unwrap();
    use dlkf::{EulerAngles, Quaternion};
    let rows = |q: Quaternion<f64>| {
        let q = format!("{},{},{},{}", q.w, q.x, q.y, q.z);
        format!("t,qw,qx,qy,qz\n0,{q}\n1,{q}\n2,{q}\n")
    };
    // the truth: pitch 10°, heading 30° (NED); the tilt-only estimate: pitch 10°, yaw 0
    let truth_q = Quaternion::from_euler(EulerAngles::from_degrees(0.0, 10.0, 30.0));
    let truth = write(dir.path(), "truth.csv", &rows(truth_q));
    let tilt_q = Quaternion::from_euler(EulerAngles::from_degrees(0.0, 10.0, 0.0));
    let tilt = write(dir.path(), "tilt.csv", &rows(tilt_q));
    // the same orientation in ENU (NED → ENU: a half turn about the north-east axis)
    let h = std::f64::consts::FRAC_1_SQRT_2;
    let enu = write(
        dir.path(),
        "enu.csv",
        &rows(Quaternion::new(0.0, h, h, 0.0) * truth_q),
    );
    let eval_against = |est: &Path, truth: &Path| {
        let a = dlkf()
            .args(["eval", "--estimate"])
            .arg(est)
            .arg("--truth")
            .arg(truth)
            .assert()
            .success();
        stderr(&a)
    };
    let eval = |est: &Path| eval_against(est, &truth);
    let err = eval(&tilt);
    assert!(
        err.contains("tilt.csv: the estimate's yaw is 0° (NED) or 90° (ENU) on every row"),
        "{err}"
    );
    // as `dlkf filter --no-mag` writes them: 9 decimals, any tilt (pitch near 90° too), either
    // frame
    let attitudes = [(150.0, -20.0), (-5.0, 89.99), (0.0, 0.0), (60.0, 45.0)];
    for (frame, turn) in [
        ("ned", Quaternion::new(1.0, 0.0, 0.0, 0.0)),
        ("enu", Quaternion::new(0.0, h, h, 0.0)),
    ] {
        let mut text = String::from("t,qw,qx,qy,qz\n");
        for (k, (roll, pitch)) in attitudes.iter().enumerate() {
            let q = (turn * Quaternion::from_euler(EulerAngles::from_degrees(*roll, *pitch, 0.0)))
                .canonical();
            text += &format!("{k},{:.9},{:.9},{:.9},{:.9}\n", q.w, q.x, q.y, q.z);
        }
        let file = write(dir.path(), &format!("tilt-{frame}.csv"), &text);
        let err = eval(&file);
        assert!(
            err.contains("the estimate's yaw is 0° (NED) or 90° (ENU)"),
            "{frame}: {err}"
        );
    }
    // a level truth of yaw 0° (NED) is tilt-only in NED, not in ENU: an ENU tilt-only estimate
    // against it is warned about (the truth's "tilt-only" look silenced the warning), an NED one
    // not (its yaw errors are the truth's, 0°)
    let level = write(
        dir.path(),
        "level.csv",
        &rows(Quaternion::new(1.0, 0.0, 0.0, 0.0)),
    );
    let level_enu = write(
        dir.path(),
        "level-enu.csv",
        &rows(Quaternion::new(0.0, h, h, 0.0)),
    );
    let err = eval_against(&level_enu, &level);
    assert!(
        err.contains("the estimate's yaw is 0° (NED) or 90° (ENU)"),
        "{err}"
    );
    assert!(eval_against(&level, &level).is_empty());
    let err = eval(&enu);
    assert!(err.contains("enu.csv: an inclination RMSE of"), "{err}");
    assert!(eval(&truth).is_empty());
    // a quaternion far from unit norm is used normalised, with a warning naming its line
    let loose = write(
        dir.path(),
        "loose.csv",
        &rows(Quaternion::new(
            truth_q.w * 0.5,
            truth_q.x * 0.5,
            truth_q.y * 0.5,
            truth_q.z * 0.5,
        )),
    );
    let err = eval(&loose);
    assert!(
        err.trim_end() == format!("dlkf: warning: {}: line 2: quaternion of norm 0.5, expected a unit quaternion (it is used normalised; are qw,qx,qy,qz the right columns?)", loose.display()),
        "{err}"
    );
}

/// An accelerometer x axis clipped at 2 g on 1030 rows is found with and without `--calib`:
/// the saturation check reads the raw readings, since the calibration's cross-axis term mixes
/// the (varying) y axis into x and the clipped run no longer reads one value.
#[test]
fn saturation_is_found_before_the_calibration() {
    let dir = tempfile::tempdir().unwrap();
    let mut text = String::from("t,gx,gy,gz,ax,ay,az\n");
    for k in 0..3000 {
        let x = k as f64 * 0.01;
        let ax = (30.0 * (0.5 * x).sin()).min(2.0 * 9.80665);
        text.push_str(&format!("{x},0,0,0,{ax},{},-9.8\n", 0.05 * (7.0 * x).sin()));
    }
    let input = write(dir.path(), "clipped.csv", &text);
    let clipped = text
        .lines()
        .filter(|l| l.split(',').nth(4) == Some("19.6133"))
        .count();
    assert!(clipped > 1000, "{clipped}");
    let cal = write(
        dir.path(),
        "cal.toml",
        "[accel]\nmatrix = [[1.0, 0.01, 0.0], [0.01, 1.0, 0.0], [0.0, 0.0, 1.0]]\noffset = [0.1, 0.0, 0.0]\n",
    );
    let out = dir.path().join("o.csv");
    for with_calib in [false, true] {
        let mut c = filter(&input, &out);
        if with_calib {
            c.arg("--calib").arg(&cal);
        }
        let err = stderr(&c.assert().success());
        assert!(
            err.contains(&format!(
                "clipped.csv: column `ax`: {clipped} rows read exactly 19.6133 m/s²"
            )),
            "--calib {with_calib}: {err}"
        );
    }
}
