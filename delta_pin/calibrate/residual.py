"""A learned residual: what the calibrated geometry leaves, as a function of the encoder angles.

Deflection, backlash and other non-geometric errors make the measured position differ from the best
geometric model by a smooth function of the pose. :func:`fit_residual` fits a scikit-learn model to the
calibration's residuals r(θ_enc) = p_measured − p_model(θ_enc) [m]: ``gp``, a Gaussian process (an
anisotropic RBF kernel plus white noise, hyperparameters by maximum likelihood; the better choice for the
tens to hundreds of poses a calibration measures), or ``mlp``, a small neural network (two tanh layers,
L-BFGS). Inputs and outputs are standardized. :meth:`ResidualModel.predict` adds nothing but numpy.

**The file** (``.npz``, written by :meth:`ResidualModel.save`, read by :func:`load_residual`) holds only
arrays: ``format`` = ``"delta_pin.calibration_residual"``, ``version`` = 1, ``kind`` (``gp`` or ``mlp``),
the standardization (``x_mean``, ``x_scale``, ``y_mean``, ``y_scale``, each (3,)), ``robot`` (the TOML text
of the calibrated robot the residual belongs to, :meth:`DeltaParams.to_toml`), and for ``gp`` the training
inputs ``x_train`` (n, 3, standardized), the weights ``alpha`` (n, 3), ``length_scale`` (3,) and
``amplitude``; for ``mlp`` ``activation`` and the layers ``w0, b0, w1, b1, …``. It is read with
``allow_pickle=False``: loading a file runs no code from it (a pickled scikit-learn model would — never
unpickle a model file you did not make). Predictions from the file equal scikit-learn's own to rounding
(tested).

scikit-learn is needed to fit, not to predict: the optional extra ``calibration``
(``pip install "delta_pin[calibration]"``).
"""

from __future__ import annotations

import contextlib
import warnings
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import ConvergenceError, InvalidParametersError, MissingDependencyError, as_count, check_batch
from ..params import DeltaParams

FORMAT = "delta_pin.calibration_residual"
VERSION = 1
KINDS = ("gp", "mlp")
INSTALL = 'pip install "delta_pin[calibration]"'
MLP_LAYERS = (16,)
"""Hidden layers of the ``mlp`` residual: one of 16 tanh units. On the deflection example (120 poses) it
leaves 25 µm held out where two layers of 16 leave 29–90 µm and take 40× longer (measured)."""
MLP_ALPHA = 0.1
"""The network's L2 penalty (on standardized data): tens of poses and 3 inputs overfit below it (0.01: 37 µm)."""
MLP_ITERATIONS = 2000
"""L-BFGS iterations at most (reaching the cap is not an error: the held-out error judges the fit)."""


@dataclass(frozen=True)
class ResidualModel:
    """A fitted residual model: encoder angles (N, 3) [rad] → position correction (N, 3) [m].

    Attributes:
        kind: ``gp`` or ``mlp``; robot: the calibrated robot's TOML text it was fitted against;
        arrays: the model's arrays (see the module's doc).
    """

    kind: str
    robot: str
    arrays: dict[str, np.ndarray] = field(repr=False)

    def predict(self, theta_enc: object) -> np.ndarray:
        """The correction to add to the geometric model's position [m], (N, 3) (or (3,) for one pose)."""
        theta, single = check_batch(theta_enc, "encoder angles")
        a = self.arrays
        x = (theta - a["x_mean"]) / a["x_scale"]
        if self.kind == "gp":
            d = (x[:, None, :] - a["x_train"][None]) / a["length_scale"]
            y = float(a["amplitude"]) * np.exp(-0.5 * np.einsum("nkd,nkd->nk", d, d)) @ a["alpha"]
        else:
            h = x
            layers = int(a["layers"])
            act = np.tanh if str(a["activation"]) == "tanh" else (lambda v: np.maximum(v, 0.0))
            for k in range(layers):
                h = h @ a[f"w{k}"] + a[f"b{k}"]
                if k < layers - 1:
                    h = act(h)
            y = h
        out = a["y_mean"] + a["y_scale"] * y
        return out[0] if single else out

    def check_robot(self, params: DeltaParams) -> None:
        """Refuse a robot other than the one the residual was fitted against.

        Raises:
            InvalidParametersError: the geometry differs (the residual corrects that geometry, no other).
        """
        if params.to_toml() != self.robot:
            raise InvalidParametersError("the residual model was fitted against another robot: give the calibrated "
                                         "parameter file it was saved with (--params CALIBRATED.toml)", "params", None)

    def save(self, path: str | Path) -> None:
        """Write the model as ``.npz`` (see the module's doc); ``path`` is used as given."""
        arrays = {"format": np.array(FORMAT), "version": np.array(VERSION), "kind": np.array(self.kind),
                  "robot": np.array(self.robot), **self.arrays}
        savez: Callable[..., None] = np.savez  # numpy's stub reads **arrays as its allow_pickle flag
        with open(path, "wb") as file:
            savez(file, **arrays)


def load_residual(path: str | Path) -> ResidualModel:
    """Read a residual model file (no pickles: ``allow_pickle=False``).

    Raises:
        InvalidParametersError: not such a file, another format or version, or arrays missing or malformed.
    """
    try:
        with np.load(path, allow_pickle=False) as data:
            arrays = {k: np.asarray(data[k]) for k in data.files}
    except (OSError, ValueError, EOFError) as exc:
        # numpy's own text for pickled data advises loading it unsafely: never pass that on
        reason = "not an archive of arrays (pickled data are never loaded)" if "pickle" in str(exc) else str(exc)
        raise InvalidParametersError(f"{path}: not a residual model file (.npz): {reason}", "residual", str(path)) \
            from None
    if str(arrays.get("format", "")) != FORMAT:
        raise InvalidParametersError(f"{path}: not a delta_pin residual model (format {FORMAT!r} expected)",
                                     "residual", str(path))
    if arrays.get("version") is None or int(arrays["version"]) != VERSION:
        raise InvalidParametersError(f"{path}: residual model version {arrays.get('version')} is not {VERSION}",
                                     "residual", str(path))
    kind = str(arrays.pop("kind", ""))
    robot = str(arrays.pop("robot", ""))
    for key in ("format", "version"):
        arrays.pop(key)
    needed = ["x_mean", "x_scale", "y_mean", "y_scale"]
    needed += ["x_train", "alpha", "length_scale", "amplitude"] if kind == "gp" else ["layers", "activation"]
    if kind not in KINDS or any(k not in arrays for k in needed):
        raise InvalidParametersError(f"{path}: a residual model of kind {kind!r} needs {', '.join(needed)}",
                                     "residual", str(path))
    model = ResidualModel(kind, robot, arrays)
    try:
        probe = model.predict(np.zeros(3))
    except (KeyError, ValueError, IndexError) as exc:
        raise InvalidParametersError(f"{path}: malformed residual model ({exc})", "residual", str(path)) from None
    if not np.all(np.isfinite(probe)):
        raise InvalidParametersError(f"{path}: the residual model predicts non-finite values", "residual", str(path))
    return model


def residual_path(toml_path: str | Path) -> Path:
    """Where the residual model of a calibrated parameter file is saved: beside it, ``NAME.residual.npz``."""
    path = Path(toml_path)
    return path.with_name(f"{path.stem}.residual.npz")


def _sklearn() -> object:
    try:
        import sklearn
    except ImportError:
        raise MissingDependencyError(f"the learned residual needs scikit-learn: {INSTALL}", "sklearn", INSTALL) \
            from None
    return sklearn


def fit_residual(kind: str, theta_enc: object, residual: object, robot: DeltaParams, *, seed: int = 0) -> ResidualModel:
    """Fit a residual model to residuals (N, 3) [m] = measured − geometric position at encoder angles (N, 3).

    Args:
        kind: ``gp`` or ``mlp``; robot: the calibrated robot the residuals are relative to; seed: the
            network's initialization (``mlp``) and the GP's optimizer restarts.

    Raises:
        InvalidParametersError: an unknown kind, malformed arrays, fewer than 5 poses.
        MissingDependencyError: scikit-learn is not installed.
    """
    if not isinstance(kind, str) or kind not in KINDS:
        raise InvalidParametersError(f"residual kind must be one of {', '.join(KINDS)}, got {kind!r}", "kind", kind)
    x_raw, _ = check_batch(theta_enc, "encoder angles")
    y_raw, _ = check_batch(residual, "residuals", samples=len(x_raw))
    if len(x_raw) < 5:
        raise InvalidParametersError(f"a residual model needs at least 5 poses, got {len(x_raw)}", "poses", len(x_raw))
    seed = as_count(seed, "seed", 0)
    _sklearn()
    x_mean, x_scale = x_raw.mean(axis=0), _scale(x_raw)
    y_mean, y_scale = y_raw.mean(axis=0), _scale(y_raw)
    x, y = (x_raw - x_mean) / x_scale, (y_raw - y_mean) / y_scale
    arrays = {"x_mean": x_mean, "x_scale": x_scale, "y_mean": y_mean, "y_scale": y_scale}
    if kind == "gp":
        from sklearn.gaussian_process import GaussianProcessRegressor
        from sklearn.gaussian_process.kernels import RBF, ConstantKernel, WhiteKernel

        kernel = (ConstantKernel(1.0, (1e-3, 1e3)) * RBF(np.ones(3), (1e-2, 1e2))
                  + WhiteKernel(1e-2, (1e-8, 1e1)))
        gp = GaussianProcessRegressor(kernel, normalize_y=False, n_restarts_optimizer=0, random_state=seed)
        with _quiet():
            gp.fit(x, y)
        product = gp.kernel_.k1
        arrays |= {"x_train": x, "alpha": np.asarray(gp.alpha_).reshape(len(x), 3),
                   "length_scale": np.asarray(product.k2.length_scale, dtype=float).reshape(3),
                   "amplitude": np.array(float(product.k1.constant_value))}
    else:
        from sklearn.neural_network import MLPRegressor

        net = MLPRegressor(hidden_layer_sizes=MLP_LAYERS, activation="tanh", solver="lbfgs", alpha=MLP_ALPHA,
                           max_iter=MLP_ITERATIONS, random_state=seed)
        with _quiet():
            net.fit(x, y)
        arrays |= {"layers": np.array(len(net.coefs_)), "activation": np.array("tanh")}
        for k, (w, b) in enumerate(zip(net.coefs_, net.intercepts_, strict=True)):
            arrays[f"w{k}"], arrays[f"b{k}"] = np.asarray(w), np.asarray(b)
    model = ResidualModel(kind, robot.to_toml(), arrays)
    if not (all(np.all(np.isfinite(v)) for v in arrays.values() if v.dtype.kind == "f")
            and np.all(np.isfinite(model.predict(x_raw)))):
        raise ConvergenceError(f"the {kind} residual model's fit produced non-finite values", kind, 0)
    return model


@contextlib.contextmanager
def _quiet() -> Iterator[None]:
    """scikit-learn's optimizers, without their convergence warnings and with numpy's default error handling
    (the command line raises on overflow; a kernel optimizer's trial step may overflow harmlessly)."""
    from sklearn.exceptions import ConvergenceWarning

    with warnings.catch_warnings(), np.errstate(all="ignore"):
        warnings.simplefilter("ignore", ConvergenceWarning)
        yield


def _scale(values: np.ndarray) -> np.ndarray:
    """Per-column standard deviation, 1 where a column is constant (nothing to scale)."""
    s = values.std(axis=0)
    return np.where(s > 0.0, s, 1.0)
