#!/usr/bin/python3
"""The page in a real browser: Debian's chromium, headless, driven by chromium-driver through
python3-selenium, against a running system started by `launch/run-local.sh --web PORT`.

Usage: browser_test.py ROOT BUILD DOMAIN [SCREENSHOT.png] [--agents K]

Checks, with a team of K agents (default 2): the K + 3 processes are listed, each with its
lane-steps/s while the phase runs; the chart's data grows (read from the Chart.js object, not
the DOM); each agent's codebook map of width B shows 2^B colours; the rate changed through the
page's own control is applied (the answer, the channel panel, every agent's width in the table).
The browser goes nowhere but 127.0.0.1: every other address goes to a proxy that is not there,
and its background services (updates, sync, safe browsing) are off.
"""
import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time

from selenium import webdriver
from selenium.webdriver.chrome.service import Service
from selenium.webdriver.common.by import By
from selenium.webdriver.support.ui import Select

argv = sys.argv[1:]
agents = 2
if "--agents" in argv:
    k = argv.index("--agents")
    agents = int(argv[k + 1])
    del argv[k:k + 2]
root, build, domain = argv[0], argv[1], int(argv[2])
screenshot = argv[3] if len(argv) > 3 else None
agent_names = [f"agent{i}" for i in range(1, agents + 1)]
process_names = ["environment", "channel"] + agent_names + ["coordinator"]
work = tempfile.mkdtemp(prefix="saic-browser-test.")
t_start = time.time()
env = dict(os.environ)
env.pop("CYCLONEDDS_URI", None)


def log(*a):
    print(f"[{time.time() - t_start:5.1f} s]", *a, flush=True)


def fail(msg):
    log("FAIL:", msg)
    raise SystemExit(1)


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def wait_for(what, f, secs):
    end = time.time() + secs
    while time.time() < end:
        v = f()
        if v:
            return v
        time.sleep(0.2)
    fail(f"{what} within {secs} s")


def main(driver_box):
    port = free_port()
    shutil.copy(os.path.join(root, "tests/data/small.pbtxt"), work)
    out = open(os.path.join(work, "run.log"), "w")
    run = subprocess.Popen(
        ["timeout", "--kill-after=2", "120", "bash", os.path.join(root, "launch/run-local.sh"),
         "--build", build, "--config", os.path.join(work, "small.pbtxt"), "--scheme", "saic",
         "--bits", "2", "--rate-set", "1 2", "--greedy-episodes", "30000000", "--seed", "3",
         "--domain", str(domain), "--out", os.path.join(work, "dds"), "--timeout-s", "20",
         "--agents", str(agents), "--web", str(port)], stdout=out, stderr=subprocess.STDOUT, env=env,
        start_new_session=True)
    driver_box.append(run)
    o = webdriver.ChromeOptions()
    o.binary_location = "/usr/bin/chromium"
    for a in ["--headless=new", "--no-sandbox", "--disable-gpu", "--window-size=1400,1480",
              "--no-first-run", "--no-default-browser-check", "--disable-background-networking",
              "--disable-component-update", "--disable-sync", "--disable-default-apps",
              "--disable-domain-reliability", "--disable-client-side-phishing-detection",
              "--disable-features=Translate,OptimizationHints,MediaRouter,AutofillServerCommunication",
              "--no-pings", "--proxy-server=http://127.0.0.1:9", f"--user-data-dir={work}/chromium"]:
        o.add_argument(a)
    d = webdriver.Chrome(service=Service("/usr/bin/chromedriver"), options=o)
    driver_box.append(d)
    # The page is up before the run is (saic-web starts first); it fills as the run goes.
    wait_for("the page", lambda: _get(d, port), 20)
    names = wait_for(f"the {len(process_names)} processes in the table",
                     lambda: _names(d) if len(_names(d)) == len(process_names) else None, 40)
    if names != process_names:
        fail(f"processes listed: {names}, expected {process_names}")
    log(f"processes listed: {names}")
    length = lambda: d.execute_script(
        "return window.saicChart ? window.saicChart.data.datasets[1].data.length : -1")
    n0 = wait_for("chart data", lambda: length() if length() > 0 else None, 20)
    time.sleep(2)
    n1 = length()
    if n1 <= n0:
        fail(f"the chart's data did not grow: {n0} then {n1} points")
    log(f"chart data grew from {n0} to {n1} points")
    # Greedy execution: both widths trained; each map shows 2^B colours.
    wait_for("greedy execution", lambda: "greedy_execution" in d.find_element(By.ID, "phase-now").text, 60)
    # (read in one script: the page redraws its tables and maps twice a second)
    maps = d.execute_script("""return [...document.querySelectorAll('.map')].map((m) => ({
        agent: m.dataset.agent, bits: Number(m.dataset.bits), inUse: m.classList.contains('in-use'),
        colours: new Set([...m.querySelectorAll('.cell')].map(
            (c) => getComputedStyle(c).backgroundColor)).size }));""")
    for bits in (1, 2):
        of = [m for m in maps if m["bits"] == bits]
        if len(of) != agents:
            fail(f"{len(of)} maps of B = {bits}, expected one per agent: {maps}")
        for m in of:
            if m["colours"] != 2 ** bits:
                fail(f"agent {m['agent']}'s B = {bits} map: {m['colours']} colours")
    in_use = [m["agent"] for m in maps if m["inUse"] and m["bits"] == 2]
    if in_use != [str(i) for i in range(1, agents + 1)]:
        fail(f"maps of B = 2 outlined as in use: {in_use}")
    # Every process of the running phase with its lane-steps/s.
    rates = _rates(d)
    for _ in range(30):
        if all(re.fullmatch(r"[0-9]+", r) for r in rates.values()):
            break
        time.sleep(0.2)
        rates = _rates(d)
    else:
        fail(f"lane-steps/s of every process within 6 s: {rates}")
    log(f"lane-steps/s: {rates}")
    log("maps: 2 colours at B = 1, 4 at B = 2; B = 2 in use")
    # The page's own control: budget 1.
    field = d.find_element(By.ID, "set-bits")
    field.clear()
    field.send_keys("1")
    d.find_element(By.ID, "set-apply").click()
    answer = wait_for("the control's answer", lambda: re.search(
        r"applied: version (\d+), budget 1 bits from tick (\d+)", d.find_element(By.ID, "channel-answer").text), 10)
    wait_for("the channel panel showing C = 1",
             lambda: "budget C = 1 bits" in d.find_element(By.ID, "channel-state").text, 5)
    wait_for("every agent at B = 1 in the table", lambda: _bits(d) == ["1"] * agents, 6)
    wait_for("the maps of B = 1 outlined", lambda: d.execute_script(
        "return document.querySelectorAll(\".map.in-use[data-bits='1']\").length") == agents, 5)
    log(f"the page's control: version {answer[1]} applied from tick {answer[2]}; agents at B = 1")
    # The sender selector: 'all' (the default), then one entry per agent of the run; agent 2
    # alone at 2 bits: every sender's budget shown, the agents stay at the largest trained B
    # under all of them (1).
    options = d.execute_script(
        "return [...document.querySelectorAll('#set-agent option')].map((o) => [o.value, o.textContent])")
    want = [["0", "all"]] + [[str(i), f"agent {i}"] for i in range(1, agents + 1)]
    if options != want or d.find_element(By.ID, "set-agent").get_attribute("value") != "0":
        fail(f"the sender selector: {options}, expected {want} with 'all' chosen")
    Select(d.find_element(By.ID, "set-agent")).select_by_value("2")
    field.clear()
    field.send_keys("2")
    d.find_element(By.ID, "set-apply").click()
    per_sender = ", ".join("2" if i == 2 else "1" for i in range(1, agents + 1))
    answer = wait_for("the control's answer for agent 2", lambda: re.search(
        rf"applied: version (\d+), budget 1 bits \(per sender {per_sender}\) from tick (\d+)",
        d.find_element(By.ID, "channel-answer").text), 10)
    wait_for("the channel panel showing every sender's budget",
             lambda: f"budget C = 1 bits (per sender {per_sender})" in
             d.find_element(By.ID, "channel-state").text, 5)
    time.sleep(1)
    if _bits(d) != ["1"] * agents:
        fail(f"the agents' widths after agent 2's budget rose alone: {_bits(d)}")
    log(f"the sender selector: agent 2 at 2 bits from version {answer[1]}; budgets {per_sender}, "
        "agents still at B = 1")
    time.sleep(2.5)  # the width marks in the chart, a few more points
    if screenshot:
        d.save_screenshot(screenshot)
        log(f"screenshot {screenshot}")
    errors = [e for e in d.get_log("browser") if e["level"] == "SEVERE"]
    if errors:
        fail(f"the browser's console: {errors}")


def _get(d, port):
    d.get(f"http://127.0.0.1:{port}/")
    return d.title == "saic live view"


def _names(d):
    return d.execute_script(
        "return [...document.querySelectorAll('#processes tbody tr')].map((r) => r.dataset.name)")


def _rates(d):  # the lane-steps/s column of every row, by process
    return d.execute_script("""return Object.fromEntries([...document.querySelectorAll(
        '#processes tbody tr')].map((r) => [r.dataset.name, r.cells[9].textContent]))""")


def _bits(d):  # the bits column of the agents' rows
    return d.execute_script("""return [...document.querySelectorAll('#processes tbody tr')]
        .filter((r) => r.dataset.name.startsWith('agent')).map((r) => r.cells[11].textContent)""")


box = []
try:
    main(box)
    print("browser test: ok")
finally:
    for x in reversed(box):
        if isinstance(x, subprocess.Popen):
            if x.poll() is None:
                os.killpg(x.pid, signal.SIGTERM)
                try:
                    x.wait(timeout=5)
                except subprocess.TimeoutExpired:
                    os.killpg(x.pid, signal.SIGKILL)
        else:
            x.quit()
    shutil.rmtree(work, ignore_errors=True)
