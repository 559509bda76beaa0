#!/usr/bin/env python3
"""saic-web beside a small real run (launch/run-local.sh), on loopback, on its own domain.

Usage: web_test.py ROOT BUILD DOMAIN

Checks: /api/state field by field against `saic-ctl status` (and results, codebooks); a rate
change by POST applied by the channel (its log) and followed by both agents (their logs, their
width in the state); every bad request refused with its status and message and nothing changed;
the token (401), Host and Origin (403) rules; bound elsewhere without a token it does not start;
two setters at once (saic-ctl and saic-web) never both succeed for one version; 20 event streams
(16 served, 4 refused) while a POST and a GET succeed; malformed HTTP and a silent client; a
killed agent shows as lost within 3 s; with the channel killed too a POST gets 503.
Every child runs under `timeout` and is killed at the end; nothing is left running.
"""
import http.client
import json
import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time

root, build, domain = sys.argv[1], sys.argv[2], int(sys.argv[3])
ctl = os.path.join(build, "tools/ctl/saic-ctl")
web = os.path.join(build, "web/saic-web")
work = tempfile.mkdtemp(prefix="saic-web-test.")
children = []
env = dict(os.environ)
env.pop("CYCLONEDDS_URI", None)  # the embedded loopback configuration
t_start = time.time()


def log(*a):
    print(f"[{time.time() - t_start:5.1f} s]", *a, flush=True)


def fail(msg):
    log("FAIL:", msg)
    raise SystemExit(1)


def start(name, secs, *cmd):
    out = open(os.path.join(work, name + ".log"), "w")
    p = subprocess.Popen(["timeout", "--kill-after=2", str(secs), *cmd], stdout=out,
                         stderr=subprocess.STDOUT, env=env, start_new_session=True)
    children.append(p)
    return p


def read(name):
    try:
        with open(os.path.join(work, name)) as f:
            return f.read()
    except FileNotFoundError:
        return ""


def await_text(name, pattern, secs, proc=None):
    end = time.time() + secs
    while time.time() < end:
        m = re.search(pattern, read(name))
        if m:
            return m
        if proc is not None and proc.poll() is not None:
            m = re.search(pattern, read(name))
            return m
        time.sleep(0.1)
    return None


def request(port, method, path, body=None, headers=None, timeout=5):
    c = http.client.HTTPConnection("127.0.0.1", port, timeout=timeout)
    h = {"Host": f"127.0.0.1:{port}"}
    h.update(headers or {})
    c.request(method, path, body=body, headers=h)
    r = c.getresponse()
    data = r.read()
    c.close()
    return r.status, data


def state(port):
    status, data = request(port, "GET", "/api/state")
    if status != 200:
        fail(f"GET /api/state: {status} {data[:200]}")
    return json.loads(data)


def post(port, obj_or_text, headers=None):
    body = obj_or_text if isinstance(obj_or_text, (str, bytes)) else json.dumps(obj_or_text)
    h = {"Content-Type": "application/json"}
    h.update(headers or {})
    status, data = request(port, "POST", "/api/channel", body, h)
    try:
        return status, json.loads(data)
    except ValueError:
        return status, {"raw": data.decode(errors="replace")}


def web_port(name, proc):
    m = await_text(name, r"listening on http://127\.0\.0\.1:(\d+)/", 10, proc)
    if not m:
        fail(f"{name} did not start: {read(name)}")
    return int(m.group(1))


def ctl_run(*args, secs=15):
    return subprocess.run(["timeout", str(secs), ctl, "--domain", str(domain), *args],
                          capture_output=True, text=True, env=env)


def parse_status(text):
    """saic-ctl status's table: {name: {column: value}} (up to the empty line)."""
    rows = {}
    for line in text.splitlines()[1:]:
        if not line.strip():
            break
        f = line.split(None, 12)
        keys = ["process", "role", "agent", "pid", "state", "phase", "kind", "episode", "ticks",
                "checkpoint", "bits", "drops", "detail"]
        rows[f[0]] = dict(zip(keys, f + [""] * (13 - len(f))))
    return rows


def drops_text(d):
    return ",".join(f"{k}={v}" for k, v in d.items()) or "-"


def main():
    # 1. The run: pac for B = 1 and 2, then a long greedy execution (switching width with the
    #    budget); saic-web beside it.
    shutil.copy(os.path.join(root, "tests/data/small.pbtxt"), work)
    run = start("run", 100, "bash", os.path.join(root, "launch/run-local.sh"), "--build", build,
                "--config", os.path.join(work, "small.pbtxt"), "--scheme", "pac", "--bits", "2",
                "--rate-set", "1 2", "--greedy-episodes", "30000000",
                "--seed", "3", "--domain", str(domain), "--out", os.path.join(work, "dds"),
                "--timeout-s", "20")
    w = start("web", 100, web, "--domain", str(domain), "--port", "0", "--max-streams", "16")
    port = web_port("web.log", w)
    token = "0123456789abcdef-test-token"
    with open(os.path.join(work, "token"), "w") as f:
        f.write(token + "\n")
    wt = start("web_token", 100, web, "--domain", str(domain), "--port", "0", "--token-file",
               os.path.join(work, "token"))
    tport = web_port("web_token.log", wt)
    # Bound elsewhere without a token: refused at once (exit 2), before it binds anything.
    r = subprocess.run(["timeout", "10", web, "--domain", str(domain), "--port", "0", "--bind",
                        "0.0.0.0"], capture_output=True, text=True, env=env)
    if r.returncode != 2 or "token-file" not in r.stderr + r.stdout:
        fail(f"--bind 0.0.0.0 without a token: exit {r.returncode}: {r.stderr}{r.stdout}")
    log(f"saic-web on port {port}, with a token on {tport}; --bind 0.0.0.0 alone refused")

    if not await_text("dds/agent1.log", r"greedy execution, trained B: 1 2", 60, run):
        fail("no greedy execution: " + read("run.log") + read("dds/coordinator.log")[-2000:])
    time.sleep(1.5)  # a status report of the phase from every process

    # 2. The state field by field against saic-ctl status (episodes bracketed by two states).
    a = state(port)
    st = ctl_run("status", "--seconds", "1.5")
    b = state(port)
    if st.returncode != 0:
        fail(f"saic-ctl status: {st.stderr}")
    rows = parse_status(st.stdout)
    wa = {p["name"]: p for p in a["processes"]}
    wb = {p["name"]: p for p in b["processes"]}
    names = ["environment", "channel", "agent1", "agent2", "coordinator"]
    if list(rows) != names or [p["name"] for p in b["processes"]] != names:
        fail(f"processes: ctl {list(rows)}, web {[p['name'] for p in b['processes']]}")
    for n in names:
        c, x, y = rows[n], wa[n], wb[n]
        want = {"role": y["role"], "agent": str(y["agent"]), "pid": str(y["pid"]),
                "state": y["state"], "phase": str(y["phase"]), "kind": y["kind"],
                "checkpoint": "-" if y["checkpoint"] is None else str(y["checkpoint"]),
                "bits": "-" if y["bits"] is None else str(y["bits"]),
                "drops": drops_text(y["drops"]), "detail": y["detail"]}
        for k, v in want.items():
            if c[k].strip() != v:
                fail(f"{n}.{k}: saic-ctl '{c[k]}', saic-web '{v}'")
        if not (x["episode"] <= int(c["episode"]) <= y["episode"]):
            fail(f"{n}.episode: saic-ctl {c['episode']} outside saic-web's {x['episode']}..{y['episode']}")
        ticks = float(c["ticks"])
        lo, hi = min(x["ticks_per_s"], y["ticks_per_s"]), max(x["ticks_per_s"], y["ticks_per_s"])
        if ticks > 0 and not (0.5 * lo <= ticks <= 2 * hi + 1):
            fail(f"{n}.ticks_per_s: saic-ctl {ticks}, saic-web {lo}..{hi}")
        if not y["alive"] or y["restarts"] != 0:
            fail(f"{n}: alive {y['alive']} restarts {y['restarts']}")
    # The progress below the table: the same phase, its K, episodes done bracketed.
    m = re.search(r"^progress run (\d+) phase (\d+) kind (\S+) scheme (\S+) bits (\d+) "
                  r"episodes_done (\d+) of (\d+)", st.stdout, re.M)
    pa, pb = a["progress"][-1], b["progress"][-1]
    if not m or (int(m[1]), int(m[2]), m[3], m[4], int(m[5]), int(m[7])) != (
            pb["run"], pb["phase"], pb["kind"], pb["scheme"], pb["bits"], pb["episodes"]) \
            or not (pa["episodes_done"] <= int(m[6]) <= pb["episodes_done"]):
        fail(f"progress: saic-ctl '{m and m[0]}', saic-web {pb}")
    if len(b["progress"]) < 10 or not any(p["return_average"] is not None for p in b["progress"]):
        fail(f"{len(b['progress'])} progress points, no moving average")
    kinds = [mk["kind"] for mk in b["marks"] if mk["type"] == "phase"]
    if kinds[-1] != "greedy_execution" or "decentralized" not in kinds:
        fail(f"phase marks {kinds}")
    # The results, to the digit saic-ctl prints.
    res = ctl_run("results")
    ctl_results = sorted(re.findall(r"^\s*1 (\S+)\s+(\d+)\s+(\S+)\s+(\S+)\s+(\S+)", res.stdout, re.M))
    web_results = sorted((r["scheme"], str(r["bits"]), f"{r['objective']:.9f}",
                          f"{r['optimum']:.9f}", f"{r['normalized']:.6f}") for r in b["results"])
    if not ctl_results or ctl_results != web_results:
        fail(f"results: saic-ctl {ctl_results}, saic-web {web_results}")
    # The codebooks: every width of both agents, the maps saic-ctl prints.
    for agent in (1, 2):
        show = ctl_run("codebook", "show", "--agent", str(agent))
        for cb in (c for c in b["codebooks"] if c["agent"] == agent):
            head = (f"codebook run {cb['run']} agent {agent} scheme 4 bits {cb['bits']} "
                    f"version {cb['version']} grid {cb['grid']} goal {cb['goal']}")
            at = show.stdout.find(head)
            if at < 0:
                fail(f"saic-ctl shows no '{head}': {show.stdout}")
            lines = show.stdout[at:].splitlines()[1:1 + cb["grid"]]
            n = cb["grid"]
            for i, line in enumerate(lines):
                y = n - 1 - i
                cells = line.split("|")[1].split()
                want = ["G" if x + n * y == cb["goal"] - 1 else str(cb["codes"][x + n * y])
                        for x in range(n)]
                if cells != want:
                    fail(f"agent {agent} B = {cb['bits']} row {y + 1}: saic-ctl {cells}, web {want}")
        if sorted(c["bits"] for c in b["codebooks"] if c["agent"] == agent) != [1, 2]:
            fail(f"agent {agent}'s codebooks: {[c['bits'] for c in b['codebooks']]}")
    log("state = saic-ctl status, results and codebooks, field by field")

    # 3. Bad requests: refused with what is wrong, and nothing changes.
    version = state(port)["channel"]["settings_version"]
    big = '{"bits": 1, "erasure": 0' + " " * 4000 + "}"
    bad = [
        ({"bits": 31}, 400, "out of range"), ({"bits": -1}, 400, "out of range"),
        ({"bits": 1.5}, 400, "whole number"), ({"bits": 1, "erasure": 2}, 400, "erasure 2"),
        ({"bits": 1, "flip": -0.5}, 400, "flip"), ('{"bits": "two"}', 400, "not a number"),
        ('{"bits": null}', 400, "not a number"), ({"bits": 1, "budget": 2}, 400, "unknown field"),
        ({"erasure": 0.1}, 400, "missing"), ("bits=1", 400, "not a JSON object"),
        ('{"bits": 1', 400, "not JSON"), (big, 400, "body too large"),
        ({"bits": 1, "agent": 0}, 400, "agent 0"), ({"bits": 1, "agent": 3}, 400, "the run has 2 agents"),
        ("x" * 100000, 413, ""),
    ]
    for body, code, words in bad:
        s, out = post(port, body)
        if s != code or words not in out.get("error", ""):
            fail(f"POST {str(body)[:40]!r}: {s} {out}, expected {code} '{words}'")
    s, out = post(port, {"bits": 1}, {"Host": "evil.example:%d" % port})
    if s != 403 or "Host" not in out.get("error", ""):
        fail(f"POST with a foreign Host: {s} {out}")
    s, out = post(port, {"bits": 1}, {"Origin": "http://evil.example"})
    if s != 403 or "Origin" not in out.get("error", ""):
        fail(f"POST with a foreign Origin: {s} {out}")
    s, _ = request(port, "GET", "/api/state", headers={"Host": "attacker.example"})
    if s != 403:
        fail(f"GET with a rebound Host: {s}")
    s, _ = request(port, "GET", "/api/state", headers={"Origin": f"http://localhost:{port}"})
    if s != 200:
        fail(f"GET with the server's own Origin: {s}")
    # The token: none or a wrong one is 401.
    for h in ({}, {"Authorization": "Bearer wrong-token-wrong-token"}, {"Authorization": token}):
        s, out = post(tport, {"bits": 1}, h)
        if s != 401:
            fail(f"POST to the token server with {h}: {s} {out}")
    # Malformed HTTP and a silent client: answered or dropped, the server goes on.
    with socket.create_connection(("127.0.0.1", port), timeout=5) as sk:
        sk.sendall(b"NONSENSE\x00\x01 / HTTP/9\r\n\r\n")
        answer = sk.recv(200)
        if not answer.startswith(b"HTTP/1.1 400"):
            fail(f"malformed request: {answer!r}")
    silent = socket.create_connection(("127.0.0.1", port), timeout=5)
    silent.sendall(b"GET /api/state HTTP/1.1\r\nHost: 127.0.0.1")  # and nothing more
    time.sleep(1)
    if state(port)["channel"]["settings_version"] != version:
        fail("a refused request changed the channel's settings")
    log(f"{len(bad)} bad bodies, Host, Origin, token (3), malformed and silent clients refused; "
        f"settings still version {version}")

    # 4. A rate change by POST: applied by the channel from a step, the agents follow.
    s, out = post(port, {"bits": 1})
    if s != 200:
        fail(f"POST bits 1: {s} {out}")
    t = out["from_tick"]
    if not re.search(rf"settings version {out['version']} \(request {out['request']}\) from tick "
                     rf"{t}: budget 1 bits", read("dds/channel.log")):
        fail(f"the channel's log lacks version {out['version']} from tick {t}")
    for agent in (1, 2):
        if not await_text(f"dds/agent{agent}.log", rf"B = 1 from tick {t + 1} ", 5):
            fail(f"agent {agent} did not switch to B = 1 at tick {t + 1}")
    end = time.time() + 4
    while time.time() < end:
        sb = state(port)
        bits = [p["bits"] for p in sb["processes"] if p["role"] == "agent"]
        if bits == [1, 1]:
            break
        time.sleep(0.2)
    else:
        fail(f"the agents' widths in the state: {bits}")
    marks = [(mk["type"], mk.get("bits", mk.get("budget"))) for mk in sb["marks"]]
    if ("rate", 1) not in marks or marks.count(("width", 1)) < 2:
        fail(f"marks after the change: {marks}")
    # With the token, the token server sets it back to 2.
    s, out2 = post(tport, {"bits": 2}, {"Authorization": "Bearer " + token})
    if s != 200 or out2["version"] != out["version"] + 1:
        fail(f"POST with the token: {s} {out2}")
    log(f"rate change applied from tick {t}, agents at B = 1 from {t + 1}; token write applied")
    # A budget for one sender ("agent"): the other's kept; every sender's in the answer and the
    # state; both agents at the largest trained B under both budgets (1); then one budget again.
    s, out = post(port, {"bits": 1, "agent": 2})
    if s != 200 or out["budget"] != 1 or out["sender_budgets"] != [2, 1]:
        fail(f"POST bits 1 agent 2: {s} {out}")
    t = out["from_tick"]
    if not re.search(rf"settings version {out['version']} \(request {out['request']}\) from tick "
                     rf"{t}: budget 1 bits \(per sender 2,1\)", read("dds/channel.log")):
        fail(f"the channel's log lacks version {out['version']} per sender from tick {t}")
    for agent in (1, 2):
        if not await_text(f"dds/agent{agent}.log", rf"B = 1 from tick {t + 1} \(budget 2,1\)", 5):
            fail(f"agent {agent} did not switch to B = 1 at tick {t + 1} under budgets 2,1")
    if state(port)["channel"]["sender_budgets"] != [2, 1]:
        fail(f"the state's channel: {state(port)['channel']}")
    s, out3 = post(port, {"bits": 2})
    if s != 200 or out3["sender_budgets"] != [2, 2]:
        fail(f"POST bits 2 after agent 2's: {s} {out3}")
    log(f"sender 2 alone at 1 bit from tick {t}: budgets [2, 1], agents at B = 1 from {t + 1}; "
        "one budget again")

    # 5. Two setters at once, each asking for its own budget: saic-ctl (1) and saic-web (2);
    #    then the two saic-webs (1 and 2), which read the same version and so collide: the
    #    channel applies one, drops the other, and only the applied one reports success.
    conflicts = 0
    for round_ in range(8):
        got = {}
        together = threading.Barrier(2)  # both requests leave at the same moment

        def by_ctl(budget):
            together.wait()
            r = ctl_run("channel", "set", "--bits", str(budget))
            m = re.search(r"version (\d+) applied from tick (\d+)", r.stdout)
            got["ctl"] = (int(m[1]), int(m[2]), budget) if r.returncode == 0 and m else r.stderr

        def by_web(name, p, budget, h):
            together.wait()
            s, o = post(p, {"bits": budget}, h)
            got[name] = (o["version"], o["from_tick"], budget) if s == 200 else (s, o)
        auth = {"Authorization": "Bearer " + token}
        if round_ < 3:  # then 5 rounds of the two saic-webs
            th = [threading.Thread(target=by_ctl, args=(1,)),
                  threading.Thread(target=by_web, args=("web", port, 2, {}))]
        else:
            th = [threading.Thread(target=by_web, args=("web", port, 1, {})),
                  threading.Thread(target=by_web, args=("web_token", tport, 2, auth))]
        for x in th:
            x.start()
        for x in th:
            x.join()
        wins = [v for v in got.values() if isinstance(v, tuple) and len(v) == 3]
        for v in got.values():
            if isinstance(v, tuple) and len(v) == 2:
                if v[0] != 409 or "another setter" not in v[1].get("error", ""):
                    fail(f"a setter failed otherwise than by a conflict: {got}")
                conflicts += 1
            elif isinstance(v, str):
                if "another setter" not in v:
                    fail(f"saic-ctl failed otherwise than by a conflict: {got}")
                conflicts += 1
        if len({v[0] for v in wins}) != len(wins):
            fail(f"two setters both report success for one version: {got}")
        if not wins:
            fail(f"neither setter succeeded: {got}")
        channel = read("dds/channel.log")
        for version_, tick, budget in wins:
            if not re.search(rf"settings version {version_} \(request [0-9a-f]+\) from tick {tick}: "
                             rf"budget {budget} bits", channel):
                fail(f"a success the channel did not apply: version {version_} tick {tick} "
                     f"budget {budget}")
        log(f"two setters, round {round_ + 1}: {got}")
    if conflicts == 0:
        fail("no two setters ever collided")

    # 6. 20 event streams: 16 served (each gets the state), 4 refused; a POST and a GET meanwhile.
    streams, codes = [], []
    for _ in range(20):
        c = http.client.HTTPConnection("127.0.0.1", port, timeout=5)
        c.request("GET", "/api/events", headers={"Host": f"127.0.0.1:{port}"})
        r = c.getresponse()
        codes.append(r.status)
        if r.status == 200:
            first = r.readline() + r.readline() + r.readline()
            if b"event: state" not in first:
                fail(f"a stream began with {first!r}")
            streams.append((c, r))
        else:
            r.read()
            c.close()
    if codes.count(200) != 16 or codes.count(503) != 4:
        fail(f"20 streams: {codes}")
    t0 = time.time()
    s, out = post(port, {"bits": 1})
    dt = time.time() - t0
    if s != 200 or dt > 2.5:
        fail(f"POST with 16 streams open: {s} {out} in {dt:.2f} s")
    if state(port)["web"]["streams"] != 16:
        fail(f"streams counted: {state(port)['web']}")
    # Every stream carries the change: the rate mark of that version.
    for c, r in streams:
        buf = b""
        end = time.time() + 3
        while b'"type":"rate"' not in buf and time.time() < end:
            buf += r.readline()
        if b'"type":"rate"' not in buf:
            fail("a stream did not carry the rate change")
        c.close()
    log(f"20 streams: 16 served, 4 refused (503); POST applied in {dt:.2f} s meanwhile")
    silent.close()

    # 7. A killed agent is shown lost within 3 s (then the run ends: the coordinator names it).
    victim = next(p for p in state(port)["processes"] if p["name"] == "agent2")["pid"]
    os.kill(victim, signal.SIGKILL)
    t0 = time.time()
    while time.time() - t0 < 3:
        if not next(p for p in state(port)["processes"] if p["name"] == "agent2")["alive"]:
            break
        time.sleep(0.1)
    else:
        fail("agent2 not shown lost within 3 s of kill -9")
    log(f"agent2 killed: lost in the state after {time.time() - t0:.1f} s")
    # No channel any more: a POST gets 503 (after 3 s without statistics).
    os.kill(next(p for p in state(port)["processes"] if p["name"] == "channel")["pid"],
            signal.SIGKILL)
    time.sleep(3.5)
    s, out = post(port, {"bits": 2})
    if s != 503 or "no channel" not in out.get("error", ""):
        fail(f"POST without a channel: {s} {out}")
    if w.poll() is not None:
        fail(f"saic-web ended: {read('web.log')}")
    drops = state(port)["web"]["drops"]
    if drops:
        fail(f"saic-web dropped samples of a healthy run: {drops}")
    log("no channel: 503; saic-web still serving; it dropped nothing")


try:
    main()
    print("web system test: ok")
finally:
    for p in children:
        if p.poll() is None:
            os.killpg(p.pid, signal.SIGTERM)
    for p in children:
        try:
            p.wait(timeout=3)
        except subprocess.TimeoutExpired:
            os.killpg(p.pid, signal.SIGKILL)
    if os.environ.get("SAIC_KEEP_WORKDIR"):
        print("kept", work)
    else:
        shutil.rmtree(work, ignore_errors=True)
