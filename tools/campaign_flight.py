"""One flight of a campaign, for tools/campaign.py: `fly` (what a Ray task runs) writes the
flight's world, starts its processes (tools/px4_sitl_flight.py or
tools/ardupilot_sitl_flight.py in network and PID namespaces of their own, or `sixdof run`
and tools/autopilot_standin.py), stops them at the timeout, scores the flight from the
script's summary, the ULog or the plant's CSV, and returns its row; and the command lines
of a flight (the mission as the script's arguments, the command that flies it again alone).
"""

import csv
import ctypes
import json
import math
import os
import re
import shlex
import signal
import subprocess
import sys
import time

from campaign_spec import MISSION

HERE = os.path.dirname(os.path.abspath(__file__))


# ---- one flight ------------------------------------------------------------------------------

def _child_setup(nice=None):
    """What a flight's process needs, set in the child before exec (a preexec_fn):

    * SIGKILL when the process that started it dies (Linux prctl PR_SET_PDEATHSIG), so a
      flight does not outlive a killed Ray worker;
    * no signal blocked or ignored: a Ray worker blocks SIGINT, and a signal mask outlives
      exec, so PX4 and the plant would never see the SIGINT that stops them cleanly (PX4
      closes its ULog on it);
    * the campaign's niceness (`nice -n 10 tools/campaign.py ...`): Ray starts its workers
      15 nicer than itself (its RAY_worker_niceness), which would put the flights below
      everything else on the machine. Lowering a niceness needs root; without it the
      worker's stays.
    """
    if nice is not None:
        try:
            os.setpriority(os.PRIO_PROCESS, 0, nice)
        except OSError:
            pass
    signal.pthread_sigmask(signal.SIG_SETMASK, [])
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, signal.SIG_DFL)
    try:
        ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGKILL)
    except (OSError, AttributeError):
        pass


def isolated(cmd):
    """`cmd` in new network and PID namespaces: only loopback, brought up; when the command
    ends (or is killed) every process it started ends with it (the PID namespace's init)."""
    flags = ["--net", "--pid", "--fork", "--kill-child"]
    if os.geteuid() != 0:
        flags.insert(0, "--map-root-user")
    return ["unshare", *flags, "--", "sh", "-c", 'ip link set lo up && exec "$0" "$@"', *cmd]


class InstanceLock:
    """The lowest PX4 instance number no flight on this machine holds: our own flock on
    /tmp/sixdof-campaign-instance-N.lock, and PX4's /tmp/px4_lock-N not locked by a PX4
    (main.cpp's get_server_running; that file and /tmp/px4-sock-N are per machine, not per
    network namespace)."""

    def __init__(self, limit=200):
        import fcntl
        for n in range(limit):
            fd = os.open(f"/tmp/sixdof-campaign-instance-{n}.lock", os.O_RDWR | os.O_CREAT, 0o666)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                os.close(fd)
                continue
            if self._px4_free(n, fcntl):
                self.n, self.fd = n, fd
                return
            os.close(fd)
        raise RuntimeError(f"no free PX4 instance below {limit} on this machine")

    @staticmethod
    def _px4_free(n, fcntl):
        path = f"/tmp/px4_lock-{n}"
        if not os.path.exists(path):
            return True
        try:
            fd = os.open(path, os.O_RDWR)
        except OSError:
            return False
        try:
            fcntl.lockf(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            return True
        except OSError:
            return False
        finally:
            os.close(fd)  # releases the probe's lock

    def release(self):
        os.close(self.fd)


def run_process(cmd, log_path, timeout_s, nice=None, cwd=None):
    """(exit code or None, timed out, wall s): SIGINT to the group at the timeout (the flight
    scripts then stop PX4 and the plant), SIGKILL 60 s later."""
    t0 = time.monotonic()
    with open(log_path, "w") as log:
        log.write("$ " + shlex.join(cmd) + "\n")
        log.flush()
        proc = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT,
                                stdin=subprocess.DEVNULL, cwd=cwd, start_new_session=True,
                                preexec_fn=lambda: _child_setup(nice))
        timed_out = False
        try:
            proc.wait(timeout_s)
        except subprocess.TimeoutExpired:
            timed_out = True
            for sig, grace in ((signal.SIGINT, 60), (signal.SIGKILL, 30)):
                try:
                    os.killpg(proc.pid, sig)
                except ProcessLookupError:
                    pass
                try:
                    proc.wait(grace)
                    break
                except subprocess.TimeoutExpired:
                    continue
    return proc.returncode, timed_out, time.monotonic() - t0


def _read_json(path):
    try:
        with open(path) as f:
            return json.load(f)
    except (OSError, ValueError):
        return None


def _crashed(run_dir):
    try:
        with open(os.path.join(run_dir, "sixdof.log"), errors="replace") as f:
            for line in f:
                if "CRASHED" in line:
                    return line.strip()[-200:]
    except OSError:
        pass
    return None


def _last_line(path, prefix):
    try:
        with open(path, errors="replace") as f:
            lines = [ln.strip() for ln in f if ln.startswith(prefix)]
        return lines[-1][:300] if lines else ""
    except OSError:
        return ""


def ulog_scores(run_dir):
    """ULog figures of tools/ulog_report.py, where the flight left a ULog."""
    import glob
    ulogs = sorted(glob.glob(os.path.join(run_dir, "*.ulg")))
    if not ulogs:
        return {}
    sys.path.insert(0, HERE)
    import ulog_report
    rep = ulog_report.analyse(ulogs[-1])
    t = rep["truth"]
    return {"att_err_rms_deg": t.get("attitude_err_rms_deg"),
            "horiz_err_rms_m": t.get("horiz_err_rms_m"),
            "failsafes": rep.get("failsafe_activations"), "ulog_pass": rep["pass"]}


def standin_scores(run_dir, target_alt, hold_s):
    """Hold figures from the plant's CSV (truth): over the last hold_s of simulated time, the
    largest |height above the start - target| and the largest horizontal distance from the
    window's first position (the stand-in holds altitude and attitude, not position)."""
    rows = []
    with open(os.path.join(run_dir, "sixdof.csv")) as f:
        for r in csv.DictReader(f):
            rows.append((float(r["t_s"]), float(r["north_m"]), float(r["east_m"]),
                         -float(r["down_m"])))
    if not rows:
        return {}
    h0 = rows[0][3]
    win = [r for r in rows if r[0] >= rows[-1][0] - hold_s]
    n0, e0 = win[0][1], win[0][2]
    return {"hold_alt_err_max_m": max(abs(r[3] - h0 - target_alt) for r in win),
            "hold_pos_err_max_m": max(math.hypot(r[1] - n0, r[2] - e0) for r in win)}


def fly(job):
    """One flight; always returns its row (what went wrong is its outcome and message)."""
    t0 = time.monotonic()
    row = {"run": job["run"], **job["values"], "outcome": "error", "pass": False,
           "flight_pass": None, "ulog_pass": None, "hold_alt_err_max_m": None,
           "hold_pos_err_max_m": None, "att_err_rms_deg": None, "horiz_err_rms_m": None,
           "failsafes": None, "real_time_factor": None, "wall_s": None, "exit_code": None,
           "seed": job["seed"], "instance": None, "message": "", "run_dir": job["run_rel"]}
    lock = None
    try:
        run_dir = job["run_dir"]
        os.makedirs(run_dir, exist_ok=True)
        world = os.path.join(run_dir, "world.toml")
        with open(world, "w") as f:
            f.write(job["world_text"])
        runner, m = job["runner"], job["mission"]
        py = sys.executable
        summary_path = os.path.join(run_dir, "summary.json")
        if os.path.exists(summary_path):
            os.remove(summary_path)
        if runner in ("px4", "ardupilot"):
            if runner == "px4":
                lock = InstanceLock()
                instance = lock.n
                cmd = [py, os.path.join(HERE, "px4_sitl_flight.py"), "--px4-build",
                       job["px4_build"]]
            else:
                instance = 0
                cmd = [py, os.path.join(HERE, "ardupilot_sitl_flight.py"), "--ardupilot",
                       job["ardupilot"], "--no-netns"]
            cmd += ["--sixdof", job["sixdof"], "--instance", str(instance), "--out", run_dir,
                    "--world", world, "--seed", str(job["seed"]), "--summary-json",
                    summary_path] + job["script_args"]
            row["instance"] = instance
            rc, timed_out, wall = run_process(isolated(cmd), os.path.join(run_dir, "run.log"),
                                              job["timeout_s"], job["nice"])
            s = _read_json(summary_path) or {}
            fig = s.get("figures", {})
            row.update(hold_alt_err_max_m=fig.get("hold_alt_err_max_m"),
                       hold_pos_err_max_m=fig.get("hold_pos_err_max_m"),
                       real_time_factor=fig.get("real_time_factor"))
            if runner == "px4":
                row["flight_pass"] = s.get("flight_ok")
                u = s.get("ulog")
                scores = ({"att_err_rms_deg": u.get("attitude_err_rms_deg"),
                           "horiz_err_rms_m": u.get("horiz_err_rms_m"),
                           "failsafes": u.get("failsafe_activations"), "ulog_pass": u.get("pass")}
                          if u else ulog_scores(run_dir))  # a ULog the script did not score
                row.update({k: v for k, v in scores.items() if v is not None})
            else:
                row["flight_pass"] = s.get("pass")
                row.update(att_err_rms_deg=fig.get("att_err_rms_deg"),
                           horiz_err_rms_m=fig.get("pos_h_err_rms_m"))
            passed = bool(s.get("pass")) and rc == 0
            row["message"] = _last_line(os.path.join(run_dir, "flight.txt"), "FLIGHT:")
            have_summary = bool(s)
        else:
            instance = job["instance_base"] + job["run"]
            row["instance"] = instance
            plant_cmd = [job["sixdof"], "run", "--airframe", m["airframe"], "--instance",
                         str(instance), "--speed", "max", "--quiet", "--world", world,
                         "--log", os.path.join(run_dir, "sixdof.csv"), "--seed",
                         str(job["seed"])]
            with open(os.path.join(run_dir, "sixdof.log"), "w") as plant_log:
                plant = subprocess.Popen(plant_cmd, stdout=plant_log, stderr=subprocess.STDOUT,
                                         stdin=subprocess.DEVNULL, start_new_session=True,
                                         preexec_fn=lambda: _child_setup(job["nice"]))
            try:
                cmd = [py, os.path.join(HERE, "autopilot_standin.py"), "--instance",
                       str(instance), "--expect-alt", str(m["target_alt_m"]), "--log",
                       os.path.join(run_dir, "standin.csv"), "--wall-timeout",
                       str(job["timeout_s"])] + job["script_args"]
                rc, timed_out, wall = run_process(cmd, os.path.join(run_dir, "standin.log"),
                                                  job["timeout_s"] + 10, job["nice"])
            finally:
                if plant.poll() is None:
                    plant.send_signal(signal.SIGINT)
                    try:
                        plant.wait(10)
                    except subprocess.TimeoutExpired:
                        plant.kill()
                        plant.wait()
            figures = _last_line(os.path.join(run_dir, "standin.log"), "standin-figures:")
            sim = re.search(r"sim_s=([0-9.]+)", figures)
            if sim and wall > 0:
                row["real_time_factor"] = float(sim.group(1)) / wall
            try:
                row.update(standin_scores(run_dir, m["target_alt_m"], m["hold_s"]))
            except (OSError, KeyError, ValueError) as exc:
                row["message"] = f"no plant CSV to score: {exc}"
            passed = rc == 0
            row["flight_pass"] = passed
            row["message"] = row["message"] or _last_line(
                os.path.join(run_dir, "standin.log"), "standin: RESULT")
            have_summary = rc in (0, 1)
        row["exit_code"] = rc
        row["pass"] = passed
        crash = _crashed(run_dir)
        if timed_out:
            row["outcome"] = "timeout"
            row["message"] = f"killed after {job['timeout_s']:g} s wall; " + row["message"]
        elif crash:
            row["outcome"] = "crash"
            row["message"] = crash
        elif passed:
            row["outcome"] = "pass"
        elif have_summary and rc in (0, 1):
            row["outcome"] = "fail"
        else:
            row["outcome"] = "error"
            row["message"] = row["message"] or f"exit {rc}, no results; see {run_dir}"
    except Exception as exc:  # the row records it; the campaign goes on
        row["outcome"] = "error"
        row["message"] = f"{type(exc).__name__}: {exc}"
    finally:
        if lock is not None:
            lock.release()
    row["wall_s"] = time.monotonic() - t0
    with open(os.path.join(job["run_dir"], "row.json"), "w") as f:
        json.dump(row, f, indent=1)
    return row


# ---- a flight's command lines ------------------------------------------------------------

def script_args(spec):
    """The mission table as the flight script's arguments (the runner's own flags)."""
    out = []
    for key, v in spec["mission"].items():
        flag = MISSION[spec["runner"]][key][1]
        if flag is None:
            continue
        if key == "params":
            for a in v:
                out += [flag, a]
        else:
            out += [flag, str(v)]
    return out


def refly_command(meta, run):
    cmd = [sys.executable, os.path.join(HERE, "campaign.py"), meta["spec"], "--only", str(run),
           "--out", os.path.join(meta["out"], f"refly-{run}")]
    for key in ("px4_build", "ardupilot", "sixdof"):
        if meta.get(key):
            cmd += ["--" + key.replace("_", "-"), meta[key]]
    return shlex.join(cmd)
