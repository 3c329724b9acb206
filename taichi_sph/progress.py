"""A one-line progress bar on stderr: physical time, steps per second, time left."""
import sys
import time


class Progress:
    def __init__(self, t_end, enabled=True, stream=sys.stderr, unit="s"):
        self.t_end = max(t_end, 1e-30)
        self.unit = unit
        self.enabled = enabled
        self.stream = stream
        self.tty = getattr(stream, "isatty", lambda: False)()
        self.start = time.perf_counter()
        self.last = 0.0
        self.interval = 0.25 if self.tty else 10.0

    def update(self, t, steps, force=False):
        if not self.enabled:
            return
        now = time.perf_counter()
        if not force and now - self.last < self.interval:
            return
        self.last = now
        elapsed = now - self.start
        frac = min(max(t / self.t_end, 0.0), 1.0)
        rate = steps / elapsed if elapsed > 0 else 0.0
        left = elapsed * (1 - frac) / frac if frac > 0 else float("nan")
        bar = "#" * int(30 * frac)
        if self.unit == "s":
            line = (f"[{bar:<30}] t = {t:.4g}/{self.t_end:.4g} s  {steps} steps  "
                    f"{rate:.0f} steps/s  {left:.0f} s left")
        else:
            line = f"[{bar:<30}] {t:g}/{self.t_end:g} {self.unit}  {elapsed:.0f} s elapsed  {left:.0f} s left"
        if self.tty:
            self.stream.write("\r" + line)
        else:
            self.stream.write(line + "\n")
        self.stream.flush()

    def close(self, t, steps):
        if self.enabled:
            self.update(t, steps, force=True)
            if self.tty:
                self.stream.write("\n")
                self.stream.flush()
