"""A reinforcement-learning baseline: skrl's PPO (JAX) choosing modules (needs the ``rl`` extra).

PPO plays the upper layer of the paper's architecture in the Gymnasium
environment's ``"module"`` mode (:mod:`evorob.soccer.env`): each step it
chooses one of the 11 modules from the 18 observations (12 image features, 6
visibility flags), and the module runs until its termination constraint
(Eq. 2, the fixed p_i of section 4.2) ends it. No activation constraints: the
environment reports them in ``info["action_mask"]`` but PPO may choose any
module, so the comparable GA condition is (2) "termination constraints". The
reward is the environment's: +1 for a goal, -1 for an own goal.

:func:`train_ppo` trains on a ``gymnasium.make_vec`` vector of ``num_envs``
copies in one process (synchronous, autoreset in the same step) and logs a
learning curve row per PPO update. :func:`evaluate_policy` then plays a policy
on the trials the study re-tests each GA run's best individual on:
``test_trials`` trials drawn from the generator of
:data:`evorob.soccer.study.TEST_SEED`, the same start positions and random
streams, so the goal rates compare directly. :func:`run_ppo` tests the trained
policy twice: greedy (:func:`greedy_policy`, the module of highest
probability, as Eq. 3 picks the module of highest value) and sampled as in
training (:func:`sampled_policy`). :func:`summarise_seeds` sets several seeds
beside a study's results.

Hyper-parameters are skrl's PPO defaults except where :class:`PPOSettings`
says otherwise, and why (the paper has no RL baseline, so none come from it).
"""

from __future__ import annotations

import csv
import dataclasses
import io
import json
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

try:
    import flax.linen as nn
    import jax
    import jax.numpy as jnp
    from skrl.agents.jax.ppo import PPO, PPO_CFG
    from skrl.memories.jax import RandomMemory
    from skrl.models.jax import CategoricalMixin, DeterministicMixin, Model
    from skrl.trainers.jax import SequentialTrainerCfg
    from skrl.utils import set_seed
except ImportError as exc:  # pragma: no cover - depends on the installed extras
    raise ImportError("evorob.soccer.rl needs skrl and JAX: pip install 'evorob[rl]'") from exc

import gymnasium as gym

from evorob.errors import ConfigError
from evorob.io import atomic_write_pickle, atomic_write_text
from evorob.soccer.config import SoccerConfig
from evorob.soccer.env import ENV_ID, SoccerEnv
from evorob.soccer.modules import N_MODULES
from evorob.soccer.physics import initial_state
from evorob.soccer.rollout import draw_trials
from evorob.soccer.study import TEST_SEED

__all__ = [
    "CURVE_FIELDS",
    "PPORun",
    "PPOSettings",
    "curve_csv",
    "evaluate_policy",
    "greedy_policy",
    "plot_learning_curves",
    "random_policy",
    "run_ppo",
    "sampled_policy",
    "summarise_seeds",
    "train_ppo",
]

#: Columns of the learning curve, one row per PPO update.
CURVE_FIELDS: tuple[str, ...] = (
    "update",
    "env_steps",
    "physics_steps",
    "episodes",
    "window_episodes",
    "mean_return",
    "goal_rate",
    "own_goal_rate",
    "policy_loss",
    "value_loss",
    "cpu_s",
)


@dataclass(frozen=True)
class PPOSettings:
    """PPO's budget and hyper-parameters.

    Attributes:
        steps: environment steps (module choices) summed over the vector's copies.
        num_envs: copies of the environment stepped together (ours: 32; the
            agent's per-step cost in JAX is the same for 8 or 32 copies, so
            more copies give more module choices per CPU-second).
        rollouts: steps per copy between updates (ours: 128, so an update
            learns from 4,096 transitions, some 10-30 episodes: with the
            only reward a goal, fewer leave most updates without one).
        learning_epochs, mini_batches: passes over a rollout and its splits
            (ours: 4 and 4, the usual PPO values; skrl's default 8 and 2).
        learning_rate: Adam's step size (3e-4, the PPO paper's; skrl's 1e-3).
        discount_factor, gae_lambda: gamma and lambda (ours: 0.999 and 0.99,
            so a goal is still felt some 100-1,000 module choices back: a
            trial is up to 600 steps and a choice lasts a few steps;
            skrl's 0.99 and 0.95 learned nothing: the first run, seed 0,
            1.5 M choices, scored 0 of 100, below random choices' 4.6 %).
        entropy_loss_scale: entropy bonus (ours: 0.01, so the policy keeps
            exploring while the only reward is a goal; skrl's default 0).
        hidden: units of the two hidden layers of the policy and value nets.
    """

    steps: int = 1_000_000
    num_envs: int = 32
    rollouts: int = 128
    learning_epochs: int = 4
    mini_batches: int = 4
    learning_rate: float = 3e-4
    discount_factor: float = 0.999
    gae_lambda: float = 0.99
    entropy_loss_scale: float = 0.01
    hidden: tuple[int, int] = field(default=(64, 64))

    def __post_init__(self) -> None:
        for name in ("steps", "num_envs", "rollouts", "learning_epochs", "mini_batches"):
            value = getattr(self, name)
            if not isinstance(value, int) or value < 1:
                raise ConfigError(f"{name}: {value!r} must be an integer >= 1")
        if self.steps < self.num_envs * self.rollouts:
            raise ConfigError(
                f"steps: {self.steps} is less than one update "
                f"(num_envs * rollouts = {self.num_envs * self.rollouts})"
            )
        if self.mini_batches > self.num_envs * self.rollouts:
            raise ConfigError(f"mini_batches: {self.mini_batches} exceeds a rollout's transitions")
        if not self.learning_rate > 0:
            raise ConfigError(f"learning_rate: {self.learning_rate!r} must be > 0")
        for name in ("discount_factor", "gae_lambda"):
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise ConfigError(f"{name}: {getattr(self, name)!r} is not in [0, 1]")
        if self.entropy_loss_scale < 0:
            raise ConfigError(f"entropy_loss_scale: {self.entropy_loss_scale!r} must be >= 0")
        if len(self.hidden) != 2 or min(self.hidden) < 1:
            raise ConfigError(f"hidden: {self.hidden!r} is not two layer sizes >= 1")


class _Policy(CategoricalMixin, Model):
    """Logits of the 11 modules: two tanh layers over the 18 observations."""

    # A dataclass field, so that flax's clones of the module keep it.
    hidden: tuple[int, ...] = (64, 64)

    def __init__(
        self,
        observation_space=None,
        action_space=None,
        hidden: tuple[int, ...] = (64, 64),
        device=None,
        **kwargs,
    ):
        Model.__init__(
            self,
            observation_space=observation_space,
            action_space=action_space,
            device=device,
            **kwargs,
        )
        self.hidden = hidden  # before the mixin, which freezes the module
        CategoricalMixin.__init__(self, unnormalized_log_prob=True)

    @nn.compact
    def __call__(self, inputs, role):
        x = inputs["observations"]
        for units in self.hidden:
            x = nn.tanh(nn.Dense(units)(x))
        return nn.Dense(self.num_actions)(x), {}


class _Value(DeterministicMixin, Model):
    """State value: the same body as the policy, one output."""

    # A dataclass field, so that flax's clones of the module keep it.
    hidden: tuple[int, ...] = (64, 64)

    def __init__(
        self,
        observation_space=None,
        action_space=None,
        hidden: tuple[int, ...] = (64, 64),
        device=None,
        **kwargs,
    ):
        Model.__init__(
            self,
            observation_space=observation_space,
            action_space=action_space,
            device=device,
            **kwargs,
        )
        self.hidden = hidden  # before the mixin, which freezes the module
        DeterministicMixin.__init__(self)

    @nn.compact
    def __call__(self, inputs, role):
        x = inputs["observations"]
        for units in self.hidden:
            x = nn.tanh(nn.Dense(units)(x))
        return nn.Dense(1)(x), {}


def _agent(settings: PPOSettings, obs_space, act_space, timesteps: int) -> PPO:
    models = {
        "policy": _Policy(obs_space, act_space, settings.hidden),
        "value": _Value(obs_space, act_space, settings.hidden),
    }
    for model in models.values():
        model.init_state_dict(role="")
    cfg = PPO_CFG(
        rollouts=settings.rollouts,
        learning_epochs=settings.learning_epochs,
        mini_batches=settings.mini_batches,
        learning_rate=settings.learning_rate,
        discount_factor=settings.discount_factor,
        gae_lambda=settings.gae_lambda,
        entropy_loss_scale=settings.entropy_loss_scale,
    )
    # No TensorBoard files and no checkpoints: the curve is ours (CURVE_FIELDS).
    cfg.experiment.write_interval = 0
    cfg.experiment.checkpoint_interval = 0
    memory = RandomMemory(memory_size=settings.rollouts, num_envs=settings.num_envs)
    agent = PPO(
        models=models,
        memory=memory,
        observation_space=obs_space,
        action_space=act_space,
        cfg=cfg,
    )
    agent.init(trainer_cfg=SequentialTrainerCfg(timesteps=timesteps, disable_progressbar=True))
    return agent


@dataclass
class PPORun:
    """A trained agent and its learning curve.

    Attributes:
        agent: the skrl PPO agent (``agent.policy`` is the trained policy).
        curve: one dict per update, keys :data:`CURVE_FIELDS`.
        cpu_s: CPU seconds of this process for the training.
        initial_params: the policy's parameters before training (a pytree of arrays).
    """

    agent: PPO
    curve: list[dict[str, float]]
    cpu_s: float
    initial_params: Any = None


def train_ppo(config: SoccerConfig, settings: PPOSettings, seed: int) -> PPORun:
    """Train PPO on ``settings.num_envs`` copies of the module-choice environment.

    ``seed`` seeds skrl (its JAX key and the memory's sampling, through
    :func:`skrl.utils.set_seed`, which also seeds NumPy's global generator:
    skrl reads it) and the vector environment's first reset; the same seed
    gives the same curve and policy.

    Raises:
        ConfigError: a negative seed.
    """
    if seed < 0:
        raise ConfigError(f"seed: {seed} must be >= 0")
    set_seed(seed)
    envs = gym.make_vec(
        ENV_ID,
        num_envs=settings.num_envs,
        vectorization_mode="sync",
        vector_kwargs={"autoreset_mode": gym.vector.AutoresetMode.SAME_STEP},
        config=config,
    )
    timesteps = settings.steps // settings.num_envs
    agent = _agent(settings, envs.single_observation_space, envs.single_action_space, timesteps)
    initial = jax.tree.map(np.array, agent.policy.state_dict.params)
    agent.enable_training_mode(True)
    t0 = time.process_time()
    obs, _ = envs.reset(seed=seed)
    curve: list[dict[str, float]] = []
    physics = 0
    episodes = 0
    returns: list[float] = []
    episode_return = np.zeros(settings.num_envs)
    before = np.zeros(settings.num_envs, dtype=np.int64)
    for t in range(timesteps):
        agent.pre_interaction(timestep=t, timesteps=timesteps)
        observations = jnp.asarray(obs)
        actions, _ = agent.act(observations, None, timestep=t, timesteps=timesteps)
        obs, reward, terminated, truncated, info = envs.step(np.asarray(actions).reshape(-1))
        done = terminated | truncated
        after = np.asarray(info["steps"], dtype=np.int64).copy()
        if done.any():
            after[done] = np.asarray(info["final_info"]["steps"])[done]
        physics += int((after - before).sum())
        before = np.where(done, 0, after)
        episode_return += reward
        if done.any():
            returns.extend(episode_return[done].tolist())
            episodes += int(done.sum())
            episode_return[done] = 0.0
        agent.record_transition(
            observations=observations,
            states=None,
            actions=actions,
            rewards=jnp.asarray(reward, dtype=jnp.float32).reshape(-1, 1),
            next_observations=jnp.asarray(obs),
            next_states=None,
            terminated=jnp.asarray(terminated, dtype=jnp.int8).reshape(-1, 1),
            truncated=jnp.asarray(truncated, dtype=jnp.int8).reshape(-1, 1),
            infos=info,
            timestep=t,
            timesteps=timesteps,
        )
        agent.post_interaction(timestep=t, timesteps=timesteps)
        if (t + 1) % settings.rollouts == 0:
            window = np.array(returns)
            curve.append(
                {
                    "update": len(curve) + 1,
                    "env_steps": (t + 1) * settings.num_envs,
                    "physics_steps": physics,
                    "episodes": episodes,
                    "window_episodes": len(window),
                    "mean_return": float(window.mean()) if window.size else float("nan"),
                    "goal_rate": float((window > 0).mean()) if window.size else float("nan"),
                    "own_goal_rate": float((window < 0).mean()) if window.size else float("nan"),
                    "policy_loss": float(agent.tracking_data["Loss / Policy loss"][-1]),
                    "value_loss": float(agent.tracking_data["Loss / Value loss"][-1]),
                    "cpu_s": time.process_time() - t0,
                }
            )
            returns.clear()
    envs.close()
    agent.enable_training_mode(False)
    return PPORun(agent, curve, time.process_time() - t0, initial)


class _TrialEnv(SoccerEnv):
    """The environment started from a given trial instead of one it draws itself."""

    def start(self, start: np.ndarray, stream: np.integer) -> np.ndarray:
        """Reset to ``start`` (robot x, y, heading, ball x, y) with random stream ``stream``."""
        self.reset(seed=0)
        self._state = initial_state(np.asarray(start, dtype=np.float64)[None])[0]
        self._rng = np.array([stream], dtype=np.uint64)
        return self._observe()


def greedy_policy(agent: PPO):
    """The agent's policy as ``(B, 18) -> (B,)`` module indices of highest probability."""
    policy = agent.policy

    def choose(obs: np.ndarray) -> np.ndarray:
        logits, _ = policy.apply(policy.state_dict.params, {"observations": jnp.asarray(obs)}, "")
        return np.asarray(jnp.argmax(logits, axis=-1))

    return choose


def evaluate_policy(
    choose, config: SoccerConfig, trials: int = 100, seed: int = TEST_SEED
) -> dict[str, Any]:
    """Goals of a module-choosing policy on the study's test trials.

    Args:
        choose: ``(B, 18) float32 -> (B,)`` module indices (e.g. :func:`greedy_policy`).
        config: the soccer config.
        trials: trials, drawn as :meth:`SoccerProblem.play
            <evorob.soccer.problem.SoccerProblem.play>` draws one individual's
            from the generator of ``seed``.
        seed: the generator's seed (the study's :data:`TEST_SEED`).

    Returns:
        ``goals``, ``own_goals``, ``goal_rate``, ``own_goal_rate``, ``trials``,
        ``seed``, ``module_choices_per_trial`` and ``physics_steps``.
    """
    starts, streams = draw_trials(np.random.default_rng(seed), trials, config.trial)
    envs = [_TrialEnv(config) for _ in range(trials)]
    obs = np.stack([env.start(starts[k], streams[k]) for k, env in enumerate(envs)])
    active = np.ones(trials, dtype=bool)
    outcome = np.zeros(trials)
    choices = np.zeros(trials, dtype=np.int64)
    steps = np.zeros(trials, dtype=np.int64)
    while active.any():
        idx = np.flatnonzero(active)
        # The whole batch every time (finished trials' rows are ignored): a
        # fixed shape, so a jitted policy compiles once.
        modules = np.asarray(choose(obs))[idx]
        for k, module in zip(idx, modules):
            if not 0 <= int(module) < N_MODULES:
                raise ValueError(f"the policy chose module {module}, not in 0..{N_MODULES - 1}")
            obs[k], reward, terminated, truncated, info = envs[k].step(int(module))
            choices[k] += 1
            if terminated or truncated:
                active[k] = False
                outcome[k] = reward
                steps[k] = info["steps"]
    goals = int((outcome > 0).sum())
    own = int((outcome < 0).sum())
    return {
        "trials": trials,
        "seed": seed,
        "goals": goals,
        "own_goals": own,
        "goal_rate": goals / trials,
        "own_goal_rate": own / trials,
        "module_choices_per_trial": float(choices.mean()),
        "physics_steps": int(steps.sum()),
    }


def sampled_policy(agent: PPO, rng: np.random.Generator):
    """The agent's policy as trained: each module drawn with its probability from ``rng``."""
    policy = agent.policy

    def choose(obs: np.ndarray) -> np.ndarray:
        logits, _ = policy.apply(policy.state_dict.params, {"observations": jnp.asarray(obs)}, "")
        # Gumbel-max: argmax(logits + Gumbel noise) is a draw from softmax(logits).
        return np.argmax(np.asarray(logits) + rng.gumbel(size=logits.shape), axis=-1)

    return choose


def random_policy(rng: np.random.Generator):
    """Uniformly random modules: the floor PPO should rise above."""

    def choose(obs: np.ndarray) -> np.ndarray:
        return rng.integers(0, N_MODULES, len(obs))

    return choose


def curve_csv(curve: list[dict[str, float]]) -> str:
    """The learning curve as CSV text (columns :data:`CURVE_FIELDS`)."""
    out = io.StringIO()
    writer = csv.DictWriter(out, fieldnames=CURVE_FIELDS, lineterminator="\n")
    writer.writeheader()
    for row in curve:
        writer.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in row.items()})
    return out.getvalue()


def run_ppo(
    config: SoccerConfig,
    settings: PPOSettings,
    seed: int,
    out: str | Path,
    *,
    test_trials: int = 100,
) -> dict[str, Any]:
    """Train, evaluate and write ``out/summary.json``, ``curve.csv``, ``curve.png``, ``policy.pkl``.

    The trained policy is tested twice on the study's test trials: greedy
    (``test``) and sampled as it was trained, with draws from the generator of
    ``seed`` (``test_sampled``). ``policy.pkl`` holds the settings and the
    policy's parameters (NumPy arrays). ``summary.json`` is written last: its
    presence means the run finished.

    Returns:
        The content of ``summary.json``.
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    run = train_ppo(config, settings, seed)
    t0 = time.process_time()
    test = evaluate_policy(greedy_policy(run.agent), config, trials=test_trials)
    sampled = evaluate_policy(
        sampled_policy(run.agent, np.random.default_rng(seed)), config, trials=test_trials
    )
    params = jax.tree.map(np.asarray, run.agent.policy.state_dict.params)
    atomic_write_pickle(out / "policy.pkl", {"settings": settings, "params": params})
    atomic_write_text(out / "curve.csv", curve_csv(run.curve))
    plot_learning_curves({f"seed {seed}": run.curve}, out / "curve.png")
    # The last five updates' episodes pooled (None if none ended there).
    last = [r for r in run.curve[-5:] if r["window_episodes"]]
    ended = sum(r["window_episodes"] for r in last)
    goals = sum(r["goal_rate"] * r["window_episodes"] for r in last)
    summary = {
        "agent": "skrl PPO (JAX), module choice, no activation constraints",
        "seed": seed,
        "settings": dataclasses.asdict(settings),
        "condition_comparable": "termination",
        "env_steps": run.curve[-1]["env_steps"],
        "physics_steps": run.curve[-1]["physics_steps"],
        "episodes": run.curve[-1]["episodes"],
        "updates": len(run.curve),
        "train_cpu_s": run.cpu_s,
        "test_cpu_s": time.process_time() - t0,
        "final_train_goal_rate": goals / ended if ended else None,
        "final_train_episodes": ended,
        "test": test,
        "test_sampled": sampled,
        "curve_fields": list(CURVE_FIELDS),
    }
    atomic_write_text(out / "summary.json", json.dumps(summary, indent=2) + "\n")
    return summary


def plot_learning_curves(
    curves: dict[str, list[dict[str, float]]],
    path: str | Path,
    *,
    references: dict[str, float] | None = None,
) -> Path:
    """Training goal rate per update against physics steps, one line per run.

    Args:
        curves: label -> learning curve (:data:`CURVE_FIELDS` rows).
        path: the PNG.
        references: label -> goal rate drawn as a dashed level (e.g. the GA's
            best individuals on the test trials).
    """
    from evorob.plotting import plt, save_figure

    fig, ax = plt.subplots(figsize=(7, 4))
    for label, curve in curves.items():
        x = np.array([r["physics_steps"] for r in curve], dtype=np.float64) / 1e6
        y = np.array([r["goal_rate"] for r in curve], dtype=np.float64)
        ax.plot(x, y, lw=1.2, label=f"PPO {label}")
    for k, (label, level) in enumerate((references or {}).items()):
        ax.axhline(level, ls="--", lw=1, color=f"C{len(curves) + k}", label=label)
    ax.set_xlabel("physics steps (millions, all copies)")
    ax.set_ylabel("goal rate of the episodes of each update")
    ax.set_ylim(0, 1)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="upper left")
    return save_figure(fig, path)


def summarise_seeds(
    summaries: list[dict[str, Any]],
    curves: dict[str, list[dict[str, float]]],
    out: str | Path,
    *,
    study_results: str | Path | None = None,
) -> dict[str, Any]:
    """Several seeds' runs side by side: ``out/summary.json`` and ``out/curves.png``.

    The test goal rates (``ppo``: greedy, ``ppo_sampled``: sampled) are
    averaged over seeds with their sample sd, the
    statistic the study's table gives for each condition's best individuals
    (``test_goal_rate``, ``test_goal_rate_sd``); ``study_results`` (a study's
    ``results.json``) adds those rows for comparison.

    Raises:
        ConfigError: no summaries, or ``study_results`` not a study's results.json.
    """
    if not summaries:
        raise ConfigError("summarise_seeds: no runs to summarise")
    out = Path(out)
    rates = np.array([s["test"]["goal_rate"] for s in summaries])
    drawn = np.array([s["test_sampled"]["goal_rate"] for s in summaries])
    table: dict[str, Any] = {
        "ppo_sampled": {
            "seeds": [s["seed"] for s in summaries],
            "test_goal_rate": float(drawn.mean()),
            "test_goal_rate_sd": float(drawn.std(ddof=1)) if len(drawn) > 1 else 0.0,
            "test_goal_rates": drawn.tolist(),
            "test_own_goal_rate": float(
                np.mean([s["test_sampled"]["own_goal_rate"] for s in summaries])
            ),
            "module_choices_per_trial": float(
                np.mean([s["test_sampled"]["module_choices_per_trial"] for s in summaries])
            ),
        },
        "ppo": {
            "seeds": [s["seed"] for s in summaries],
            "test_goal_rate": float(rates.mean()),
            "test_goal_rate_sd": float(rates.std(ddof=1)) if len(rates) > 1 else 0.0,
            "test_goal_rates": rates.tolist(),
            "physics_steps_per_run": float(np.mean([s["physics_steps"] for s in summaries])),
            "env_steps_per_run": float(np.mean([s["env_steps"] for s in summaries])),
            "train_cpu_s_per_run": float(np.mean([s["train_cpu_s"] for s in summaries])),
            "module_choices_per_trial": float(
                np.mean([s["test"]["module_choices_per_trial"] for s in summaries])
            ),
        },
    }
    references = {}
    if study_results is not None:
        path = Path(study_results)
        try:
            study = json.loads(path.read_text())
            conditions = {
                c: {k: row[k] for k in ("label", "seeds", "test_goal_rate", "test_goal_rate_sd")}
                for c, row in study["conditions"].items()
            }
        except (OSError, ValueError, KeyError, TypeError) as exc:
            raise ConfigError(f"{path}: not a soccer study's results.json ({exc!r})") from exc
        if study.get("test_trials") != summaries[0]["test"]["trials"]:
            raise ConfigError(
                f"{path}: its best individuals were tested on {study.get('test_trials')} "
                f"trials, PPO on {summaries[0]['test']['trials']}"
            )
        for condition, row in conditions.items():
            table[condition] = row
            references[f"GA {row['label']}"] = row["test_goal_rate"]
    figure = plot_learning_curves(curves, out / "curves.png", references=references)
    result = {"test_trials": summaries[0]["test"]["trials"], "table": table, "figure": figure.name}
    atomic_write_text(out / "summary.json", json.dumps(result, indent=2) + "\n")
    return result
