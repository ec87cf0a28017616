"""``quadhover export``: a trained PPO policy as an ONNX model or one dependency-free C file.

    quadhover export --policy pretrained --format onnx --out hover.onnx
    quadhover export --policy pretrained-robust --format c --out quadhover_policy.c
    quadhover export --policy runs/gust/model.zip --format c --out gust_policy.c   # vecnormalize.pkl beside it

Both compute, from one raw observation, what ``policy.predict(obs, deterministic=True)`` returns
(:class:`agents.policies.NormalizedSB3Policy`): the ``VecNormalize`` observation normaliser

    z = clip((obs - mean) / sqrt(var + eps), -clip_obs, clip_obs)      (in double, as numpy does)

then the actor MLP, then the model's deterministic action clipped to the action box: the mean action
(SB3's ``MlpPolicy``) or the thrust-mean action of :class:`agents.thrust_mean.ThrustMeanPolicy`,
the closed form over the clipped Gaussian (erf / exp). The value network is not exported.

The ONNX graph takes ``observation`` (float32, [batch, 12 + 4k (+ 3 with the error integral)]) and gives
``action`` (float32, [batch, 4]); its ``doc_string`` and ``metadata_props`` carry the layouts and the provenance. The C
file defines ``void quadhover_policy(const float *obs, float *action)`` (no allocation, only
<math.h>); its header comment says the same. Usage: docs/export.md.
"""

from __future__ import annotations

import hashlib
import json
import math
import textwrap
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from quadhover_env.spaces import INTEGRAL_LIMIT

from .errors import UserError
from .policies import BUILTIN, PRETRAINED_DIR, SHIPPED_MODELS, NormalizedSB3Policy, check_policy_name

FORMATS = ("onnx", "c")
"""``--format`` choices."""
NEURAL = ("pretrained", "pretrained-robust", "pretrained-crazyflie")
"""Built-in policy names that are trained SB3 models (the others are classical controllers)."""
C_FUNCTION = "quadhover_policy"
"""Name of the exported C function."""
ONNX_OPSET = 17
ONNX_IR_VERSION = 8
"""ONNX opset 17 / IR version 8 (onnx 1.12's), not the newest the onnx package writes, so older runtimes read it."""


@dataclass
class ExportConfig:
    """Export a trained PPO policy (normaliser, actor network, deterministic action) as ONNX or C."""

    policy: str = "pretrained"
    """pretrained | pretrained-robust | pretrained-crazyflie | path to a PPO model .zip (vecnormalize.pkl beside it)."""
    format: str = field(default="onnx", metadata={"choices": FORMATS})
    """onnx (one model, batch input) or c (one C99 source file, only <math.h>)."""
    out: str = ""
    """File to write (required), e.g. policy.onnx or quadhover_policy.c; an existing one is refused unless
    --overwrite."""
    overwrite: bool = False
    """Replace --out if it exists (the new file is written beside it, then moved over it)."""


@dataclass(frozen=True)
class PolicyWeights:
    """Everything an exported policy computes, as plain arrays (row-major, ``y = W x + b``)."""

    obs_mean: np.ndarray
    """Normaliser mean (float64, [n_obs])."""
    obs_std: np.ndarray
    """Normaliser scale sqrt(var + eps) (float64, [n_obs])."""
    clip_obs: float | None
    """The normalised observation is clipped to +-clip_obs (None: not normalised at all)."""
    hidden: tuple[tuple[np.ndarray, np.ndarray], ...]
    """Hidden layers (W float32 [out, in], b float32 [out]), each followed by :attr:`activation`."""
    activation: str
    """tanh or relu."""
    action_w: np.ndarray
    action_b: np.ndarray
    """Output layer: the Gaussian's mean mu."""
    sigma: np.ndarray
    """The Gaussian's std exp(log_std) (float32, [n_action]); used by the thrust-mean action only."""
    deterministic_action: str
    """mean (SB3's MlpPolicy: mu) or thrust_mean (sqrt(E[(clip(A, -1, 1) + 1)^2]) - 1, A ~ N(mu, sigma^2))."""
    action_low: np.ndarray
    action_high: np.ndarray
    """The action box the deterministic action is clipped to (float32)."""
    frame_skip: int
    """Control periods each action is held for (the model's training frame_skip)."""
    provenance: tuple[str, ...]
    """Lines saying which model this is and how it was trained."""
    error_integral: bool = False
    """Whether the observation ends with the 3 position-error integrals (the model's ``error_integral``)."""
    integral_zone: float = 0.0
    """An error entry is integrated only while its magnitude is at most this, m (0: always; the model's)."""

    @property
    def n_obs(self) -> int:
        return int(self.obs_mean.size)

    @property
    def n_action(self) -> int:
        return int(self.action_b.size)

    @property
    def action_history(self) -> int:
        return (self.n_obs - 12 - 3 * self.error_integral) // 4

    def layer_sizes(self) -> list[int]:
        return [self.n_obs, *(int(b.size) for _, b in self.hidden), self.n_action]


# ---- reading a model --------------------------------------------------------------------------------
def model_files(name: str) -> tuple[Path, Path, str]:
    """(model .zip, normaliser .pkl, shown name) of ``--policy``, as :func:`agents.policies.make_policy` reads them."""
    from .checkpoints import vecnormalize_path_for

    if name in SHIPPED_MODELS:
        model, normalizer = SHIPPED_MODELS[name]
        return model, normalizer, model.relative_to(PRETRAINED_DIR.parent.parent).as_posix()
    return Path(name), vecnormalize_path_for(name), name


def load_exportable(name: str) -> NormalizedSB3Policy:
    """The trained policy ``--policy`` names; UserError for an unknown name or a classical controller."""
    from .policies import make_policy

    check_policy_name(name)
    if name in BUILTIN and name not in NEURAL:
        raise UserError(f"cannot export {name!r}, only trained SB3 PPO models: {', '.join(NEURAL)} or a path to a "
                        "PPO model .zip")
    return make_policy(name)


def policy_weights(policy: NormalizedSB3Policy, name: str) -> PolicyWeights:
    """The arrays of an SB3 PPO ``MlpPolicy`` / ``ThrustMeanPolicy`` and its normaliser; UserError otherwise."""
    import torch as th
    from gymnasium import spaces
    from stable_baselines3 import PPO
    from stable_baselines3.common.distributions import DiagGaussianDistribution
    from stable_baselines3.common.policies import ActorCriticPolicy
    from stable_baselines3.common.torch_layers import FlattenExtractor

    from .thrust_mean import ThrustMeanPolicy

    model = policy.model
    if not isinstance(model, PPO):
        raise UserError(f"cannot export {name!r} ({type(model).__name__}), only trained SB3 PPO models")
    net = model.policy
    kind = {ActorCriticPolicy: "mean", ThrustMeanPolicy: "thrust_mean"}.get(type(net))
    if kind is None:
        raise UserError(f"cannot export {name!r}: its policy class {type(net).__name__} has no known deterministic "
                        "action (only SB3's MlpPolicy and agents.thrust_mean.ThrustMeanPolicy)")
    if (not isinstance(net.action_dist, DiagGaussianDistribution) or net.use_sde or net.squash_output
            or not isinstance(model.action_space, spaces.Box)):
        raise UserError(f"cannot export {name!r}: only a Gaussian policy (no gSDE, no squashing) on a Box action")
    if not (isinstance(model.observation_space, spaces.Box) and len(model.observation_space.shape) == 1
            and isinstance(net.pi_features_extractor, FlattenExtractor)):
        raise UserError(f"cannot export {name!r}: only a flat Box observation with SB3's FlattenExtractor")
    hidden, activation = [], None
    layers = list(net.mlp_extractor.policy_net)
    acts = {th.nn.Tanh: "tanh", th.nn.ReLU: "relu"}
    for linear, act in zip(layers[::2], layers[1::2]):
        a = acts.get(type(act))
        if not isinstance(linear, th.nn.Linear) or a is None or activation not in (None, a):
            raise UserError(f"cannot export {name!r}: only Linear layers with one activation, tanh or relu")
        activation = a
        hidden.append((_f32(linear.weight), _f32(linear.bias)))
    if len(layers) % 2:
        raise UserError(f"cannot export {name!r}: its actor network does not end with an activation")
    n_obs = int(model.observation_space.shape[0])
    vn = policy.normalizer
    if getattr(vn, "norm_obs", False):
        rms = vn.obs_rms
        mean = np.asarray(rms.mean, dtype=np.float64)
        std = np.sqrt(np.asarray(rms.var, dtype=np.float64) + vn.epsilon)
        clip_obs: float | None = float(vn.clip_obs)
    else:
        mean, std, clip_obs = np.zeros(n_obs), np.ones(n_obs), None
    if mean.shape != (n_obs,):
        raise UserError(f"cannot export {name!r}: its normaliser has {mean.size} inputs, the model {n_obs}")
    with th.no_grad():
        sigma = _f32(th.exp(net.log_std))
    return PolicyWeights(
        obs_mean=mean, obs_std=std, clip_obs=clip_obs, hidden=tuple(hidden), activation=activation or "tanh",
        action_w=_f32(net.action_net.weight), action_b=_f32(net.action_net.bias), sigma=sigma,
        deterministic_action=kind,
        action_low=np.asarray(model.action_space.low, dtype=np.float32).reshape(-1),
        action_high=np.asarray(model.action_space.high, dtype=np.float32).reshape(-1),
        frame_skip=policy.env_options.frame_skip, provenance=tuple(_provenance(name)),
        error_integral=policy.env_options.error_integral, integral_zone=policy.env_options.integral_zone,
    )


def _f32(tensor) -> np.ndarray:
    return tensor.detach().cpu().numpy().astype(np.float32).copy()


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _provenance(name: str) -> list[str]:
    """Which files, their hashes, and the training command or configuration recorded beside them."""
    model, normalizer, shown = model_files(name)
    lines = [f"model {shown} (sha256 {_sha256(model)})",
             f"normaliser {normalizer.name} beside it (sha256 {_sha256(normalizer)})"]
    for path, key in ((model.parent / "PROVENANCE.json", None), (model.parent / "config.json", "config"),
                      (model.parent.parent / "config.json", "config")):
        if not path.is_file():
            continue
        try:
            data = json.loads(path.read_text())
        except ValueError:
            continue
        if key is None:
            lines.append(f"trained: {data.get('command', '?')}")
            lines.append(f"selected: {data.get('timesteps', '?')} steps, seed {data.get('seed', '?')} "
                         "(PROVENANCE.json)")
        else:
            keep = ("algo", "scenario", "vehicle", "randomize", "action_history", "error_integral", "integral_zone",
                    "frame_skip", "timesteps", "seed")
            lines.append("trained with config.json: " + ", ".join(f"{k}={data[k]}" for k in keep if k in data))
        break
    from quadhover_env import __version__

    lines.append(f"exported by quadhover {__version__}: quadhover export --policy {name}")
    return lines


def observation_layout(k: int, error_integral: bool = False, integral_zone: float = 0.0) -> list[str]:
    """One line per observation entry (the env's table, quadhover_env/env.py)."""
    rows = ["x - x_target, north (m)", "y - y_target, east (m)", "z - z_target, down: + = too low (m)",
            "roll phi (rad)", "pitch theta (rad)", "yaw psi, wrapped to [-pi, pi) (rad)",
            "world velocity north (m/s)", "world velocity east (m/s)", "world velocity down (m/s)",
            "body roll rate p (rad/s)", "body pitch rate q (rad/s)", "body yaw rate r (rad/s)"]
    lines = [f"obs[{i}] {row}" for i, row in enumerate(rows)]
    if k:
        lines.append(f"obs[12 + 4 j .. 15 + 4 j], j = 0..{k - 1}: the action of j + 1 steps ago (rotors 1-4, "
                     "clipped to [-1, 1], newest first; at an episode start the action of the initial rotor speed)")
    if error_integral:
        lines.append(f"obs[{12 + 4 * k} .. {14 + 4 * k}]: the time integrals of obs[0], obs[1], obs[2] since the "
                     "episode start (m.s; the caller keeps them: add 0.01 s x the observed error every control "
                     + (f"period while its magnitude is at most {integral_zone:g} m (else nothing), "
                        if integral_zone > 0 else "period, ")
                     + f"clip each to +-{INTEGRAL_LIMIT:g}, zero at a start)")
    return lines


ACTION_LAYOUT = ("action[0..3]: rotors 1 (left), 2 (rear), 3 (right), 4 (front), each in [-1, 1]: "
                 "omega_i = (a_i + 1) / 2 * omega_max (1906.49 rad/s for the paper's vehicle; hover at a = -0.049)")


def describe(w: PolicyWeights) -> list[str]:
    """The header's lines: what goes in, what comes out, how often, and which model."""
    sizes = " -> ".join(map(str, w.layer_sizes()))
    normaliser = ("no observation normaliser" if w.clip_obs is None else
                  f"VecNormalize z = clip((obs - mean) / sqrt(var + eps), -{w.clip_obs}, {w.clip_obs}) (in double)")
    det = ("the mean action" if w.deterministic_action == "mean" else
           "the thrust-mean action sqrt(E[(clip(A, -1, 1) + 1)^2]) - 1, A ~ N(mu, sigma^2) (agents/thrust_mean.py)")
    hold = ("called every control period (100 Hz)" if w.frame_skip == 1 else
            f"called every {w.frame_skip} control periods (100 / {w.frame_skip} Hz), each action held in between "
            f"(the model was trained with frame_skip {w.frame_skip})")
    observation = (f"Observation: {w.n_obs} floats = 12 + 4 * action_history (action_history = {w.action_history})"
                   + (" + 3 error integrals" if w.error_integral else "")
                   + ", the raw (unnormalised) QuadHover-v0 observation:")
    computes = (f"Computes: {normaliser}, actor MLP {sizes} ({w.activation}), then {det}, clipped to the action box: "
                "policy.predict(obs, deterministic=True).")
    return [
        observation, *("  " + line for line in observation_layout(w.action_history, w.error_integral, w.integral_zone)),
        f"Action: {w.n_action} floats, {ACTION_LAYOUT}.",
        computes,
        f"Rate: {hold}.",
        "Provenance:", *("  " + line for line in w.provenance),
    ]


# ---- ONNX ---------------------------------------------------------------------------------------------
def onnx_model(w: PolicyWeights):
    """The policy as an ``onnx.ModelProto``: ``observation`` [batch, n_obs] -> ``action`` [batch, n_action]."""
    try:
        import onnx
        from onnx import TensorProto, helper, numpy_helper
    except ImportError:
        raise UserError("--format onnx needs the onnx package: pip install \"quadhover[export]\"") from None
    nodes, inits = [], []
    count = iter(range(1_000_000))

    def const(value, dtype=np.float32) -> str:
        name = f"c{next(count)}"
        inits.append(numpy_helper.from_array(np.asarray(value, dtype=dtype), name))
        return name

    def op(kind: str, *inputs: str, **attrs) -> str:
        out = f"{kind.lower()}{next(count)}"
        nodes.append(helper.make_node(kind, list(inputs), [out], **attrs))
        return out

    x = op("Cast", "observation", to=TensorProto.DOUBLE)
    x = op("Div", op("Sub", x, const(w.obs_mean, np.float64)), const(w.obs_std, np.float64))
    if w.clip_obs is not None:
        x = op("Min", op("Max", x, const(-w.clip_obs, np.float64)), const(w.clip_obs, np.float64))
    x = op("Cast", x, to=TensorProto.FLOAT)
    for weight, bias in w.hidden:
        x = op("Gemm", x, const(weight), const(bias), transB=1)
        x = op("Tanh" if w.activation == "tanh" else "Relu", x)
    mu = op("Gemm", x, const(w.action_w), const(w.action_b), transB=1)
    a = mu if w.deterministic_action == "mean" else _onnx_thrust_mean(op, const, mu, w.sigma)
    a = op("Min", op("Max", a, const(w.action_low)), const(w.action_high))
    nodes.append(helper.make_node("Identity", [a], ["action"]))
    graph = helper.make_graph(
        nodes, "quadhover_policy",
        [helper.make_tensor_value_info("observation", TensorProto.FLOAT, ["batch", w.n_obs])],
        [helper.make_tensor_value_info("action", TensorProto.FLOAT, ["batch", w.n_action])],
        inits,
    )
    model = helper.make_model(graph, producer_name="quadhover", opset_imports=[helper.make_opsetid("", ONNX_OPSET)],
                              ir_version=ONNX_IR_VERSION, doc_string="\n".join(describe(w)))
    meta = {"observation_size": str(w.n_obs), "action_history": str(w.action_history),
            "error_integral": str(w.error_integral).lower(), "integral_zone": f"{w.integral_zone:g}",
            "action_size": str(w.n_action),
            "observation_layout": "\n".join(observation_layout(w.action_history, w.error_integral, w.integral_zone)),
            "action_layout": ACTION_LAYOUT, "deterministic_action": w.deterministic_action,
            "frame_skip": str(w.frame_skip), "provenance": "\n".join(w.provenance)}
    helper.set_model_props(model, meta)
    onnx.checker.check_model(model, full_check=True)
    return model


def _onnx_thrust_mean(op, const, mu: str, sigma: np.ndarray) -> str:
    """:func:`agents.thrust_mean.thrust_mean_action` in ONNX ops (Phi(x) = (1 + erf(x / sqrt 2)) / 2)."""
    s = const(sigma)
    s2 = const(sigma * sigma)
    m = op("Add", mu, const(1.0))
    alpha = op("Div", op("Neg", m), s)
    beta = op("Div", op("Sub", const(2.0), m), s)

    def pdf(z: str) -> str:
        return op("Div", op("Exp", op("Mul", op("Mul", const(-0.5), z), z)), const(math.sqrt(2.0 * math.pi)))

    def cdf(z: str) -> str:
        return op("Mul", const(0.5), op("Add", const(1.0), op("Erf", op("Div", z, const(math.sqrt(2.0))))))

    pa, pb, ca, cb = pdf(alpha), pdf(beta), cdf(alpha), cdf(beta)
    inside = op("Add", op("Add", op("Mul", op("Add", op("Mul", m, m), s2), op("Sub", cb, ca)),
                          op("Mul", op("Mul", op("Mul", const(2.0), m), s), op("Sub", pa, pb))),
                op("Mul", s2, op("Sub", op("Mul", alpha, pa), op("Mul", beta, pb))))
    total = op("Add", inside, op("Mul", const(4.0), op("Sub", const(1.0), cb)))
    return op("Sub", op("Sqrt", op("Max", total, const(0.0))), const(1.0))


# ---- C --------------------------------------------------------------------------------------------------
def _c_floats(values: np.ndarray) -> str:
    """float32 values as C float literals that read back exactly (shortest round-trip repr)."""
    return ", ".join(repr(float(v)) + "f" for v in np.asarray(values, dtype=np.float32).reshape(-1))


def _c_doubles(values: np.ndarray) -> str:
    return ", ".join(repr(float(v)) for v in np.asarray(values, dtype=np.float64).reshape(-1))


def _wrap(text: str, indent: str = "    ", width: int = 116) -> str:
    lines, line = [], indent
    for item in text.split(" "):
        if len(line) + len(item) + 1 > width and line.strip():
            lines.append(line.rstrip())
            line = indent
        line += item + " "
    lines.append(line.rstrip())
    return "\n".join(lines)


def c_source(w: PolicyWeights) -> str:
    """The policy as one C99 file defining ``void quadhover_policy(const float *obs, float *action)``."""
    sizes = w.layer_sizes()
    widest = max(sizes[1:-1] or [1])
    header = "\n".join(" * " + part for line in describe(w) for part in textwrap.wrap(
        line.replace("*/", "* /"), 110, subsequent_indent=" " * (len(line) - len(line.lstrip()) + 4),
        break_on_hyphens=False))  # a path in the provenance cannot end the comment
    arrays = [
        f"static const double obs_mean[{w.n_obs}] = {{\n{_wrap(_c_doubles(w.obs_mean))}\n}};",
        f"/* sqrt(var + eps) */\nstatic const double obs_std[{w.n_obs}] = {{\n{_wrap(_c_doubles(w.obs_std))}\n}};",
    ]
    for i, (weight, bias) in enumerate(w.hidden):
        arrays.append(f"/* hidden layer {i}: {weight.shape[1]} -> {weight.shape[0]}, row-major [out][in] */\n"
                      f"static const float w{i}[{weight.size}] = {{\n{_wrap(_c_floats(weight))}\n}};\n"
                      f"static const float b{i}[{bias.size}] = {{\n{_wrap(_c_floats(bias))}\n}};")
    arrays.append(f"/* output layer (the Gaussian's mean): {w.action_w.shape[1]} -> {w.n_action} */\n"
                  f"static const float w_mu[{w.action_w.size}] = {{\n{_wrap(_c_floats(w.action_w))}\n}};\n"
                  f"static const float b_mu[{w.n_action}] = {{\n{_wrap(_c_floats(w.action_b))}\n}};")
    arrays.append(f"static const float action_low[{w.n_action}] = {{ {_c_floats(w.action_low)} }};\n"
                  f"static const float action_high[{w.n_action}] = {{ {_c_floats(w.action_high)} }};")
    if w.deterministic_action == "thrust_mean":
        arrays.append(f"/* the Gaussian's std exp(log_std) */\n"
                      f"static const float sigma[{w.n_action}] = {{ {_c_floats(w.sigma)} }};")

    act = "tanhf(s)" if w.activation == "tanh" else "(s > 0.0f ? s : 0.0f)"
    buffers = [f"h{i}[{widest}]" for i in range(min(len(w.hidden), 2))]
    body = [f"    float {', '.join(['z[QUADHOVER_OBS_DIM]', *buffers, 'mu[QUADHOVER_ACTION_DIM]'])};", "    int i;", "",
            "    for (i = 0; i < QUADHOVER_OBS_DIM; i++) { /* the normaliser, in double as numpy computes it */",
            "        double v = ((double)obs[i] - obs_mean[i]) / obs_std[i];"]
    if w.clip_obs is not None:
        body += [f"        if (v < -{w.clip_obs!r}) v = -{w.clip_obs!r};",
                 f"        else if (v > {w.clip_obs!r}) v = {w.clip_obs!r};"]
    body += ["        z[i] = (float)v;", "    }"]
    src = "z"
    for i, (weight, _) in enumerate(w.hidden):
        dst = f"h{i % 2}"
        body.append(f"    dense(w{i}, b{i}, {src}, {dst}, {weight.shape[1]}, {weight.shape[0]}, 1);")
        src = dst
    body.append(f"    dense(w_mu, b_mu, {src}, mu, {w.action_w.shape[1]}, QUADHOVER_ACTION_DIM, 0);")
    body += ["    for (i = 0; i < QUADHOVER_ACTION_DIM; i++) {",
             "        float a = " + ("mu[i];" if w.deterministic_action == "mean" else "thrust_mean(mu[i], sigma[i]);"),
             "        if (a < action_low[i]) a = action_low[i];",
             "        else if (a > action_high[i]) a = action_high[i];",
             "        action[i] = a;", "    }"]
    thrust_mean = "" if w.deterministic_action == "mean" else """
static float normal_pdf(float z)
{
    return expf(-0.5f * z * z) / 2.50662827f; /* sqrt(2 pi) */
}

static float normal_cdf(float z)
{
    return 0.5f * erfcf(-z * 0.707106781f); /* 1 / sqrt(2) */
}

/* sqrt(E[(clip(A, -1, 1) + 1)^2]) - 1 for A ~ N(mu, s^2): agents/thrust_mean.py, clipped_square_mean */
static float thrust_mean(float mu, float s)
{
    float m = mu + 1.0f;
    float alpha = -m / s, beta = (2.0f - m) / s;
    float pa = normal_pdf(alpha), pb = normal_pdf(beta);
    float ca = normal_cdf(alpha), cb = normal_cdf(beta);
    float inside = (m * m + s * s) * (cb - ca) + 2.0f * m * s * (pa - pb) + s * s * (alpha * pa - beta * pb);
    float total = inside + 4.0f * (1.0f - cb);
    return sqrtf(total > 0.0f ? total : 0.0f) - 1.0f;
}
"""
    return f"""/* QuadHover policy: {C_FUNCTION}(obs, action), generated by `quadhover export --format c`.
 *
{header}
 *
 * Plain C99, no allocation, only <math.h> (link with -lm): cc -O2 -std=c99 -c this_file.c
 * Declare it where you call it:  void {C_FUNCTION}(const float *obs, float *action);
 */
#include <math.h>

#define QUADHOVER_OBS_DIM {w.n_obs}
#define QUADHOVER_ACTION_DIM {w.n_action}
#define QUADHOVER_FRAME_SKIP {w.frame_skip}

{chr(10).join(arrays)}

/* y = W x + b, then the hidden activation ({w.activation}) if act */
static void dense(const float *w, const float *b, const float *x, float *y, int n_in, int n_out, int act)
{{
    int i, j;
    for (i = 0; i < n_out; i++) {{
        float s = 0.0f;
        for (j = 0; j < n_in; j++)
            s += w[i * n_in + j] * x[j];
        s += b[i];
        y[i] = act ? {act} : s;
    }}
}}
{thrust_mean}
/* obs: QUADHOVER_OBS_DIM raw observation floats; action: QUADHOVER_ACTION_DIM floats written */
void {C_FUNCTION}(const float *obs, float *action)
{{
{chr(10).join(body)}
}}
"""


# ---- the command ---------------------------------------------------------------------------------------
def export_bytes(w: PolicyWeights, fmt: str) -> bytes:
    """The exported file's contents."""
    if fmt == "onnx":
        return onnx_model(w).SerializeToString()
    return c_source(w).encode("utf-8")


def run(cfg: ExportConfig) -> int:
    """Check the options, export, write ``--out`` atomically; prints one line."""
    from .atomic import atomic_write

    if cfg.format not in FORMATS:
        raise UserError(f"unknown --format {cfg.format!r}; valid: {', '.join(FORMATS)}")
    if not cfg.out:
        example = "policy.onnx" if cfg.format == "onnx" else "quadhover_policy.c"
        raise UserError(f"give the file to write with --out, e.g. --out {example}")
    out = Path(cfg.out)
    if out.is_dir():
        raise UserError(f"--out {out} is a folder; give the file to write")
    if out.exists() and not cfg.overwrite:
        raise UserError(f"--out {out} exists; pass --overwrite to replace it")
    policy = load_exportable(cfg.policy)
    weights = policy_weights(policy, cfg.policy)
    data = export_bytes(weights, cfg.format)
    atomic_write(out, lambda tmp: Path(tmp).write_bytes(data))
    print(f"wrote {out}: {cfg.format}, {weights.n_obs} observation -> {weights.n_action} action floats "
          f"({weights.deterministic_action} action, frame_skip {weights.frame_skip})")
    return 0
