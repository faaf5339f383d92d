"""One motor axis of an emulated head: constant-velocity jog or slew to a target, hard limits.

Used by the Pelco-D emulator (degrees, raw zoom) and the fake ONVIF camera (normalised units);
the unit is whatever the caller uses consistently."""
from __future__ import annotations

from dataclasses import dataclass, field


@dataclass
class Axis:
    lo: float                     # hard mechanical limit, low end
    hi: float                     # hard mechanical limit, high end
    position: float = 0.0
    velocity: float = 0.0         # units/s while jogging (signed)
    target: float | None = None   # slew target; None while jogging or idle
    slew_speed: float = 0.0       # units/s towards target
    travelled: float = field(default=0.0, repr=False)  # total distance, for tests and logs

    def __post_init__(self):
        if not self.lo < self.hi:
            raise ValueError(f'axis limits must satisfy lo < hi, got {self.lo}, {self.hi}')
        self.position = min(max(self.position, self.lo), self.hi)

    @property
    def moving(self) -> bool:
        return self.velocity != 0.0 or self.target is not None

    def jog(self, velocity: float) -> None:
        self.target = None
        self.velocity = float(velocity)

    def slew(self, target: float, speed: float) -> None:
        if speed <= 0:
            raise ValueError(f'slew speed must be > 0, got {speed}')
        self.velocity = 0.0
        self.target = min(max(float(target), self.lo), self.hi)
        self.slew_speed = float(speed)

    def stop(self) -> None:
        self.velocity = 0.0
        self.target = None

    def step(self, dt: float) -> None:
        if dt <= 0:
            return
        start = self.position
        if self.target is not None:
            delta = self.target - self.position
            reach = self.slew_speed * dt
            if abs(delta) <= reach:
                self.position = self.target
                self.target = None
            else:
                self.position += reach if delta > 0 else -reach
        elif self.velocity:
            self.position += self.velocity * dt
            # The mechanical stop: the motor stalls there and the jog ends.
            if self.position >= self.hi or self.position <= self.lo:
                self.position = min(max(self.position, self.lo), self.hi)
                self.velocity = 0.0
        self.travelled += abs(self.position - start)
