#!/usr/bin/env python3
"""The fleet report in a real browser (issue 23): headless Chromium opens the page that
`eaplan fleet report` writes from a file:// URL and, over the DevTools protocol (on a pipe:
no port, no websocket library), checks that

- no console message or page error of level error is logged,
- no request leaves the file (every request is the file itself, or data:),
- every chart (`svg.chart`) has drawn marks (`.mark` elements with a non-empty box),
- the headline text equals the first line the CLI printed,

then takes a 1280x800 screenshot and prints the page to PDF on A4, stating its page count.

Usage: scripts/browser-test.py [--eaplan BIN] [--out DIR]
BIN defaults to $EAPLAN_BIN, else target/debug/eaplan. Without Chromium the test is skipped
with a message saying so (exit 0). The last line is `browser: N passed, M failed`.
"""

import argparse
import base64
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
TIMEOUT_S = 60


def find_chromium():
    for name in ("chromium", "chromium-browser", "google-chrome", "chrome"):
        path = shutil.which(name)
        if path:
            return path
    return None


class DevTools:
    """The DevTools protocol on --remote-debugging-pipe: JSON messages ended by NUL, commands
    on the browser's fd 3, answers and events from its fd 4."""

    def __init__(self, chromium, profile):
        to_browser_r, self.to_browser = os.pipe()
        self.from_browser, from_browser_w = os.pipe()
        # the child's fds 3 and 4: dup the pipe ends there between fork and exec
        def child_fds():
            r, w = os.dup(to_browser_r), os.dup(from_browser_w)  # above 4: no clobbering
            os.dup2(r, 3)
            os.dup2(w, 4)

        self.proc = subprocess.Popen(
            [
                chromium,
                "--headless",
                "--no-sandbox",
                "--disable-gpu",
                "--no-first-run",
                "--no-default-browser-check",
                "--disable-extensions",
                "--disable-background-networking",
                "--disable-component-update",
                "--disable-sync",
                "--hide-scrollbars",
                "--remote-debugging-pipe",
                f"--user-data-dir={profile}",
                "about:blank",
            ],
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
            preexec_fn=child_fds,
            close_fds=False,
        )
        os.close(to_browser_r)
        os.close(from_browser_w)
        self.buf = b""
        self.next_id = 0
        self.events = []

    def send(self, method, params=None, session=None):
        self.next_id += 1
        msg = {"id": self.next_id, "method": method, "params": params or {}}
        if session:
            msg["sessionId"] = session
        os.write(self.to_browser, json.dumps(msg).encode() + b"\0")
        return self.next_id

    def _read_one(self, deadline):
        while b"\0" not in self.buf:
            if time.monotonic() > deadline:
                raise TimeoutError("no answer from Chromium")
            chunk = os.read(self.from_browser, 1 << 16)
            if not chunk:
                raise RuntimeError("Chromium closed the DevTools pipe")
            self.buf += chunk
        raw, self.buf = self.buf.split(b"\0", 1)
        return json.loads(raw)

    def call(self, method, params=None, session=None):
        want = self.send(method, params, session)
        deadline = time.monotonic() + TIMEOUT_S
        while True:
            m = self._read_one(deadline)
            if m.get("id") == want:
                if "error" in m:
                    raise RuntimeError(f"{method}: {m['error']}")
                return m.get("result", {})
            self.events.append(m)

    def wait_event(self, method, session):
        deadline = time.monotonic() + TIMEOUT_S
        for i, e in enumerate(self.events):
            if e.get("method") == method and e.get("sessionId") == session:
                return self.events.pop(i)
        while True:
            m = self._read_one(deadline)
            self.events.append(m)
            if m.get("method") == method and m.get("sessionId") == session:
                return m

    def close(self):
        try:
            self.send("Browser.close")
            self.proc.wait(timeout=10)
        except Exception:
            self.proc.kill()
            self.proc.wait()
        os.close(self.to_browser)
        os.close(self.from_browser)


def pdf_pages(pdf):
    return len(re.findall(rb"/Type\s*/Page(?![A-Za-z])", pdf))


def check_page(dt, html_path, headline, shot_path, pdf_path):
    """The checks of the module docs on one page; returns a list of (name, ok, detail)."""
    results = []
    target = dt.call("Target.createTarget", {"url": "about:blank"})["targetId"]
    session = dt.call("Target.attachToTarget", {"targetId": target, "flatten": True})["sessionId"]
    for domain in ("Page", "Runtime", "Log", "Network"):
        dt.call(f"{domain}.enable", session=session)
    dt.call(
        "Emulation.setDeviceMetricsOverride",
        {"width": 1280, "height": 800, "deviceScaleFactor": 1, "mobile": False},
        session=session,
    )
    url = html_path.resolve().as_uri()
    dt.call("Page.navigate", {"url": url}, session=session)
    dt.wait_event("Page.loadEventFired", session)
    # let late events (a failed request, a console error) arrive
    dt.call("Runtime.evaluate", {"expression": "1", "awaitPromise": True}, session=session)
    page = dt.call(
        "Runtime.evaluate",
        {
            "expression": """JSON.stringify({
              headline: document.getElementById('headline').textContent,
              sections: [...document.querySelectorAll('section')].map(s => s.id),
              charts: [...document.querySelectorAll('svg.chart')].map(s => [
                s.dataset.chart,
                [...s.querySelectorAll('.mark')].filter(m => {
                  const b = m.getBBox(); return b.width > 0 || b.height > 0; }).length,
                s.getBoundingClientRect().width]),
              overflow: document.documentElement.scrollWidth > window.innerWidth})""",
            "returnByValue": True,
        },
        session=session,
    )
    info = json.loads(page["result"]["value"])
    mine = [e for e in dt.events if e.get("sessionId") == session]
    errors = []
    requests = []
    for e in mine:
        m, p = e.get("method"), e.get("params", {})
        if m == "Runtime.consoleAPICalled" and p.get("type") in ("error", "assert"):
            errors.append(f"console.{p['type']}: {p.get('args')}")
        elif m == "Runtime.exceptionThrown":
            errors.append(f"exception: {p.get('exceptionDetails', {}).get('text')}")
        elif m == "Log.entryAdded" and p.get("entry", {}).get("level") == "error":
            errors.append(f"log: {p['entry'].get('text')} {p['entry'].get('url', '')}")
        elif m == "Network.requestWillBeSent":
            requests.append(p["request"]["url"])
    outside = [u for u in requests if u != url and not u.startswith("data:")]
    results.append(("no console errors", not errors, "; ".join(errors) or "none"))
    results.append(
        ("no request leaves the file", not outside and url in requests,
         f"{len(requests)} request(s): " + ", ".join(outside or requests)))
    empty = [c[0] for c in info["charts"] if c[1] == 0]
    results.append(
        ("every chart has drawn marks", bool(info["charts"]) and not empty,
         ", ".join(f"{c[0]}: {c[1]} marks" for c in info["charts"])
         + (f"; empty: {empty}" if empty else "")))
    results.append(
        ("headline equals the CLI's", info["headline"] == headline,
         repr(info["headline"]) if info["headline"] == headline
         else f"page {info['headline']!r} != CLI {headline!r}"))
    results.append(
        ("no horizontal scroll at 1280 px", not info["overflow"], f"sections {info['sections']}"))
    shot = dt.call("Page.captureScreenshot", {"format": "png"}, session=session)
    shot_path.write_bytes(base64.b64decode(shot["data"]))
    png = shot_path.read_bytes()
    w, h = int.from_bytes(png[16:20], "big"), int.from_bytes(png[20:24], "big")
    results.append(("screenshot 1280x800", (w, h) == (1280, 800), f"{shot_path} ({w}x{h}, {len(png)} bytes)"))
    pdf = dt.call(
        "Page.printToPDF",
        {"paperWidth": 8.27, "paperHeight": 11.69, "printBackground": True,
         "preferCSSPageSize": True},
        session=session,
    )
    data = base64.b64decode(pdf["data"])
    pdf_path.write_bytes(data)
    pages = pdf_pages(data)
    boxes = set(re.findall(rb"/MediaBox\s*\[\s*0 0 ([0-9.]+) ([0-9.]+)\s*\]", data))
    a4 = bool(boxes) and all(abs(float(w) - 595.3) < 2 and abs(float(h) - 841.9) < 2 for w, h in boxes)
    results.append(("print to PDF (A4)", data.startswith(b"%PDF") and pages >= 1 and a4,
                    f"{pdf_path}: {pages} pages, {len(data)} bytes, page boxes "
                    + ", ".join(f"{w.decode()}x{h.decode()} pt" for w, h in sorted(boxes))))
    dt.call("Target.closeTarget", {"targetId": target})
    return results


def run_cli(eaplan, args):
    r = subprocess.run([eaplan, *args], capture_output=True, text=True, timeout=600)
    if r.returncode != 0:
        raise RuntimeError(f"eaplan {' '.join(args)} failed ({r.returncode}): {r.stderr.strip()}")
    return r.stdout


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--eaplan", default=os.environ.get("EAPLAN_BIN", str(ROOT / "target/debug/eaplan")))
    ap.add_argument("--out", default=str(ROOT / "target/browser-test"))
    ap.add_argument("--draws", default="200")
    a = ap.parse_args()
    chromium = find_chromium()
    if chromium is None:
        print("browser test SKIPPED: no Chromium on this machine (`apt-get install chromium` "
              "as root brings it; .ci/run does so where it can)")
        print("browser: 0 passed, 0 failed, 1 skipped")
        return 0
    version = subprocess.run([chromium, "--version"], capture_output=True, text=True).stdout.strip()
    print(f"browser test with {version or chromium}")
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    work = Path(tempfile.mkdtemp(prefix="eaplan-browser-"))
    passed = failed = 0
    try:
        fleet = work / "fleet.toml"
        fleet.write_text(run_cli(a.eaplan, ["fleet", "init"]))
        plan_b = work / "plan-b.toml"
        plan_b.write_text(fleet.read_text().replace("initial = 1 ", "initial = 3 "))
        pages = []
        report = work / "report.html"
        started = time.monotonic()
        stdout = run_cli(a.eaplan, ["fleet", "report", "--fleet", str(fleet), "--draws", a.draws,
                                    "--out", str(report)])
        print(f"  eaplan fleet report --draws {a.draws}: {time.monotonic() - started:.1f} s")
        pages.append(("report", report, stdout.splitlines()[0]))
        compared = work / "compare.html"
        stdout = run_cli(a.eaplan, ["fleet", "report", "--fleet", str(fleet), "--compare",
                                    str(plan_b), "--out", str(compared)])
        pages.append(("compare", compared, stdout.splitlines()[0]))
        dt = DevTools(chromium, work / "profile")
        try:
            dt.call("Browser.getVersion")
            for name, path, headline in pages:
                for check, ok, detail in check_page(
                        dt, path, headline, out / f"{name}-1280x800.png", out / f"{name}.pdf"):
                    print(f"  {'PASS' if ok else 'FAIL'} {name}: {check}: {detail}")
                    passed += ok
                    failed += not ok
        finally:
            dt.close()
    finally:
        shutil.rmtree(work, ignore_errors=True)
    print(f"browser: {passed} passed, {failed} failed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
