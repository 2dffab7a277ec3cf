"""tools: the jamlines executables (`jamlines`, `jamlines-produce`) found in one bin directory,
called with their output captured; a failure becomes a ToolError whose message is the tool's
own one-line error."""

import json
import os
import signal
import subprocess
import threading


class ToolError(Exception):
    """A tool exited with an unexpected status; str() is one line naming the tool and its error."""

    def __init__(self, message, returncode=None, stdout=""):
        super().__init__(message)
        self.returncode = returncode
        self.stdout = stdout


def default_bin_dir():
    """./build/bin relative to the repository (scripts/..), else ./build/bin of the cwd."""
    repo = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    cand = os.path.join(repo, "build", "bin")
    return cand if os.path.isdir(cand) else os.path.join(os.getcwd(), "build", "bin")


class _Running:
    """Child processes alive now, so that an interrupt can stop exactly those."""

    def __init__(self):
        self.lock = threading.Lock()
        self.procs = set()

    def add(self, p):
        with self.lock:
            self.procs.add(p)

    def discard(self, p):
        with self.lock:
            self.procs.discard(p)

    def interrupt_all(self):
        # SIGINT lets jamlines-produce write its checkpoint before exiting (--resume continues).
        with self.lock:
            for p in list(self.procs):
                if p.poll() is None:
                    try:
                        p.send_signal(signal.SIGINT)
                    except OSError:
                        pass


RUNNING = _Running()


def last_line(text):
    lines = [x.strip() for x in text.replace("\r", "\n").splitlines() if x.strip()]
    return lines[-1] if lines else ""


class Tools:
    def __init__(self, bin_dir):
        self.bin_dir = os.path.abspath(bin_dir)
        self.jamlines = os.path.join(self.bin_dir, "jamlines")
        self.produce = os.path.join(self.bin_dir, "jamlines-produce")

    def check(self, need_producer=True):
        """One-line reason when an executable is missing, else None."""
        need = [self.jamlines] + ([self.produce] if need_producer else [])
        for exe in need:
            if not (os.path.isfile(exe) and os.access(exe, os.X_OK)):
                return f"{exe}: not found or not executable (build it, or give --bin DIR)"
        return None

    def run(self, args, ok_codes=(0,), cwd=None):
        """Runs exe + args; returns (returncode, stdout). Raises ToolError otherwise."""
        name = os.path.basename(args[0]) + (f" {args[1]}" if os.path.basename(args[0]) == "jamlines" else "")
        try:
            p = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=cwd)
        except OSError as e:
            raise ToolError(f"{name}: cannot start {args[0]}: {e.strerror}") from None
        RUNNING.add(p)
        try:
            out, err = p.communicate()
        finally:
            RUNNING.discard(p)
        if p.returncode not in ok_codes:
            why = last_line(err) or last_line(out) or f"exit status {p.returncode}"
            if p.returncode < 0:
                why = f"killed by signal {-p.returncode}" + (f" ({last_line(err)})" if last_line(err) else "")
            # The tools name themselves ("jamlines: error: ..."); keep the subcommand in view.
            exe = os.path.basename(args[0])
            if why.startswith(exe + ":"):
                why = why[len(exe) + 1:].strip()
            raise ToolError(f"{name}: {why}", p.returncode, out)
        return p.returncode, out

    def json(self, args, ok_codes=(0,)):
        """Runs a `jamlines ... --json` command and parses its stdout."""
        rc, out = self.run(args, ok_codes)
        try:
            return rc, json.loads(out)
        except json.JSONDecodeError as e:
            raise ToolError(f"{os.path.basename(args[0])} {args[1]}: output is not JSON ({e.msg} at line {e.lineno})",
                            rc, out) from None


def write_json(path, obj):
    tmp = f"{path}.tmp{os.getpid()}"
    with open(tmp, "w", encoding="utf-8") as f:
        json.dump(obj, f, indent=1, allow_nan=False)
        f.write("\n")
    os.replace(tmp, path)


def read_json(path):
    try:
        with open(path, encoding="utf-8") as f:
            return json.load(f)
    except OSError as e:
        raise ToolError(f"{path}: cannot read: {e.strerror}") from None
    except json.JSONDecodeError as e:
        raise ToolError(f"{path}: not valid JSON ({e.msg} at line {e.lineno}); delete it to recompute") from None
