"""What the tests of the Python tools in tools/ share: the command line every one is run with
(`--tool PATH --work DIR`, from tests/tools/CMakeLists.txt), running the tool, a fresh folder per
test, and the check of a bad input's answer (one line on stderr, exit 2, nothing written)."""
import argparse
import os
import shutil
import subprocess
import sys
import unittest


class Args:
    """--tool and --work, set by main() before the tests run."""
    tool = None
    work = None


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--tool", required=True)
    ap.add_argument("--work", required=True)
    parsed, rest = ap.parse_known_args()
    Args.tool, Args.work = parsed.tool, parsed.work
    unittest.main(argv=[sys.argv[0]] + rest)


def run_tool(*args):
    """The tool under test (--tool) with `args`, its output captured."""
    return subprocess.run([sys.executable, Args.tool] + list(args), capture_output=True, text=True)


class ToolTest(unittest.TestCase):
    """A test whose self.work is a fresh folder of its own under --work."""

    def setUp(self):
        self.work = os.path.join(Args.work, self._testMethodName)
        shutil.rmtree(self.work, ignore_errors=True)
        os.makedirs(self.work)


def assert_refused(test, process, out, message=None):
    """A bad input: exit 2, one line naming it (containing `message`), `out` not written."""
    test.assertEqual(process.returncode, 2, process.stderr)
    test.assertEqual(len(process.stderr.strip().splitlines()), 1, process.stderr)
    if message is not None:
        test.assertIn(message, process.stderr)
    test.assertFalse(os.path.exists(out))
