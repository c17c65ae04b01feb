#!/usr/bin/env python3
"""The README's picture of `clothmpc view`: the default run's page in headless chromium.

  tools/plot/view_figure.py [RUN_DIR] [OUT.png] [--binary build/bin/clothmpc] [--t 10]

RUN_DIR (default runs/default, as tools/demo leaves it) gets its page written to a temporary
file; chromium (Debian's, software WebGL) takes a 1000 x 620 screenshot at --t seconds into
OUT.png (default docs/figures/view.png), written atomically. The browser test
(host/view/tests/browser_test.py) drives chromium the same way.
"""
import argparse
import os
import shutil
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run_dir", nargs="?", default=os.path.join(ROOT, "runs", "default"))
    ap.add_argument("out", nargs="?", default=os.path.join(ROOT, "docs", "figures", "view.png"))
    ap.add_argument("--binary", default=os.path.join(ROOT, "build", "bin", "clothmpc"))
    ap.add_argument("--t", type=float, default=10.0, help="the time shown [s]")
    a = ap.parse_args()
    browser = shutil.which("chromium") or "/usr/bin/chromium"
    if not os.path.exists(browser):
        sys.exit("view_figure: no chromium; tools/setup installs Debian's")
    with tempfile.TemporaryDirectory() as tmp:
        page = os.path.join(tmp, "view.html")
        subprocess.run([a.binary, "view", a.run_dir, "--out", page], check=True, stdout=subprocess.DEVNULL)
        shot = os.path.join(tmp, "view.png")
        subprocess.run([browser, "--headless", "--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
                        "--hide-scrollbars", "--no-first-run", "--user-data-dir=" + os.path.join(tmp, "profile"),
                        "--window-size=1000,620", "--screenshot=" + shot, "file://%s?t=%g" % (page, a.t)],
                       check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        os.makedirs(os.path.dirname(os.path.abspath(a.out)), exist_ok=True)
        fd, part = tempfile.mkstemp(dir=os.path.dirname(os.path.abspath(a.out)), suffix=".png")
        os.close(fd)
        shutil.copyfile(shot, part)
        os.chmod(part, 0o644)  # mkstemp's file is private; a figure of the docs is not
        os.replace(part, a.out)
    print("wrote " + a.out)


if __name__ == "__main__":
    main()
