"""The camera and the belt encoder: what the robots know of each product, and how far off it is.

A product crosses the start of the field of view at t_c = t_arrival + position/U; the first frame at or after it,
t_f = ⌈t_c·f⌉/f (frames at multiples of 1/f, f the frame rate), sees it (the line's check makes the field of view at
least U/f long, so every product is seen), and it is *known* to the robots at t_f + latency: the frame carries its
time stamp, so latency delays what the robots know, not where they think the product is. The detection measures
the product's lateral offset and its position along the line at t_f, each with an independent normal error of
standard deviation σ (``noise``). From then on the belt encoder tracks it: a robot planning at time t reads the
travel since t_f in whole counts of the encoder's resolution r (rounded), an error uniform in ±r/2.

A robot plans its intercept on that estimate, so at the pick the gripper is off the product by
e = (x̂ − x, ŷ − y), the camera's error plus the count's along the belt. A pick fails when |e| exceeds the gripper's
tolerance ε. With r = 0 the error is a 2-D normal of σ per axis and |e| is Rayleigh-distributed:
P(|e| > ε) = exp(−ε²/(2σ²)) (:func:`failure_probability`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .description import Camera
from .stream import Products


@dataclass(frozen=True, eq=False)
class Detections:
    """What the camera saw of each product (arrays (N,), in product order).

    Attributes:
        frame_time: the time of the frame that saw it [s]; known_time: when the robots know it [s].
        lateral: the measured lateral offset [m]; position: the measured position along the line at frame_time [m].
    """

    frame_time: np.ndarray
    known_time: np.ndarray
    lateral: np.ndarray
    position: np.ndarray

    def tracked(self, index: int, t: float, speed: float, resolution: float) -> float:
        """The position along the line [m] the encoder gives for product ``index`` at time ``t`` [s]: the detection
        plus the travel since its frame in whole counts of ``resolution`` [m] (exact with 0)."""
        travel = speed * (t - self.frame_time[index])
        if resolution > 0.0:
            travel = round(travel / resolution) * resolution
        return float(self.position[index] + travel)


def detect(camera: Camera, products: Products, speed: float, rng: np.random.Generator) -> Detections:
    """The detections of ``products`` on a belt at ``speed`` [m/s] by ``camera`` (module doc); the noise from
    ``rng`` (drawn even with σ = 0, so a noisy run and a clean one share the stream's other numbers)."""
    n = len(products)
    cross = products.arrival + camera.position / speed
    frame = np.ceil(cross * camera.frame_rate - 1e-12) / camera.frame_rate
    frame = np.maximum(frame, cross)  # a frame at the crossing instant itself, rounding aside
    noise = rng.standard_normal((n, 2)) * camera.noise
    return Detections(frame, frame + camera.latency, products.lateral + noise[:, 0],
                      speed * (frame - products.arrival) + noise[:, 1])


def failure_probability(tolerance: float, noise: float) -> float:
    """P(|e| > ε) for a 2-D normal error of σ = ``noise`` [m] per axis and ε = ``tolerance`` [m]:
    exp(−ε²/(2σ²)) (0 with σ = 0)."""
    if noise == 0.0:
        return 0.0
    return math.exp(-tolerance**2 / (2.0 * noise**2))
