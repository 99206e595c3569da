"""The vision experiment's config: data, Table 2's GP parameters, presets.

``paper`` is Table 2: population 2000, generations 0..100, tournament 7,
ramped half-and-half with depths 6 to 9, 450 fitness cases (six columns of
75 images), Koza's 90% crossover and 10% reproduction with a depth limit of
17 (the paper names Koza [9] and gives no other rates). Not in the paper:
a cap of 2000 nodes per program (Martin's best had 587) keeps evaluation
time bounded.

Training data: rendered hallways by default (no folders): the training run
with scene seed ``train_seed``, and for testing a run through a new hallway
(``test_seed``). With labelled folders (``data.folders``, or the older single
``data.folder``) each folder is split by image into training and test images:
at random (``test_fraction``, ``split_seed``) or, for cross-validation, into
``folds`` folds of which fold ``fold`` is the test part. The training cases
of the folders (``folder_cases``: a count per folder, repeating or sampling
its cases) and of the rendered hallway (``scene_cases``) are mixed in one
fitness; ``validate`` names folders whose images pick the reported program
(:mod:`evorob.vision.experiment`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from evorob.errors import ConfigError
from evorob.evolve.config import Config, preset
from evorob.vision.perception.baselines import BASELINES
from evorob.vision.world.camera import Camera
from evorob.vision.world.scenes import SceneConfig

__all__ = ["DataConfig", "GPSettings", "VisionConfig"]


@dataclass(frozen=True)
class DataConfig:
    """Where the fitness cases come from.

    Attributes:
        folder: a labelled image folder (the single-folder form of ``folders``).
        folders: labelled image folders to train (and test) on.
        folder_cases: per folder, its training cases: ``-1`` all of them,
            ``N`` exactly ``N`` (a seeded sample without repeats when fewer
            than it has; every case repeated and the rest sampled when more);
            missing entries are ``-1``.
        scene_cases: rendered training cases: ``None`` all of them when no
            folder is given and none otherwise, ``0`` none, ``-1`` all, ``N`` as
            for ``folder_cases``.
        case_seed: seed of the case sampling of ``folder_cases`` and ``scene_cases``.
        validate: labelled folders that pick the reported program (not trained on).
        folds: with folders: split each by image into this many folds (0: no folds,
            ``test_fraction`` instead).
        fold: with ``folds``: the fold held out for testing, ``0..folds-1``.
        fold_seed: with ``folds``: seed of the assignment of images to folds.
        scenes: how hallways are rendered.
        train_seed: scene seed of the training run.
        test_seed: scene seed of the test run (a new hallway).
        test_fraction: with ``folder``: share of its images held out for testing.
        split_seed: with ``folder``: seed of the train/test split.
        columns: fitness-case columns per image, evenly spaced (Table 2: 6); the
            test, validation and cross-validation cases always use these.
        train_columns: fitness-case columns per *training* image (``0``: ``columns``).
            Martin labelled six columns by hand; a folder labelled across its
            whole width can give each training image more cases.
        validate_fraction: with folders: share of each folder's training images
            (by image, seeded by ``split_seed``) held out of training as a
            validation part that picks the ``validated`` program, as
            ``validate`` folders do (0: none).
        greyscale: convert colour images of ``folder`` to greyscale.
        resize: ``[W, H]``: centre-crop the images of the folders to ``W:H`` and
            resize them to it; none when unset.
    """

    folder: str = ""
    folders: tuple[str, ...] = ()
    folder_cases: tuple[int, ...] = ()
    scene_cases: int | None = None
    case_seed: int = 0
    validate: tuple[str, ...] = ()
    folds: int = 0
    fold: int = 0
    fold_seed: int = 0
    scenes: SceneConfig = field(default_factory=SceneConfig)
    train_seed: int = 0
    test_seed: int = 1
    test_fraction: float = field(default=0.25, metadata={"ge": 0, "lt": 1})
    split_seed: int = 0
    columns: int = field(default=6, metadata={"ge": 1})
    train_columns: int = field(default=0, metadata={"ge": 0})
    validate_fraction: float = field(default=0.0, metadata={"ge": 0, "lt": 1})
    greyscale: bool = False
    resize: tuple[int, int] | None = None

    def __post_init__(self) -> None:
        if not 0.0 <= self.test_fraction < 1.0:
            raise ConfigError(f"data.test_fraction: must lie in [0, 1), got {self.test_fraction}")
        if self.columns < 1:
            raise ConfigError(f"data.columns: need at least 1, got {self.columns}")
        if self.train_columns < 0:
            raise ConfigError(
                f"data.train_columns: 0 (as data.columns) or at least 1, got {self.train_columns}"
            )
        if not 0.0 <= self.validate_fraction < 1.0:
            raise ConfigError(
                f"data.validate_fraction: must lie in [0, 1), got {self.validate_fraction}"
            )
        if len(self.folder_cases) > len(self.all_folders):
            raise ConfigError(
                f"data.folder_cases: {len(self.folder_cases)} counts for "
                f"{len(self.all_folders)} folder(s)"
            )
        for n in self.folder_cases:
            if n < -1 or n == 0:
                raise ConfigError(f"data.folder_cases: -1 (all) or a count >= 1, got {n}")
        if self.scene_cases is not None and self.scene_cases < -1:
            raise ConfigError(
                f"data.scene_cases: -1 (all), 0 (none) or a count, got {self.scene_cases}"
            )
        if self.folds and not self.all_folders:
            raise ConfigError("data.folds: cross-validation folds need labelled folders")
        if self.folds == 1 or self.folds < 0:
            raise ConfigError(f"data.folds: 0 (no folds) or at least 2, got {self.folds}")
        if self.folds and not 0 <= self.fold < self.folds:
            raise ConfigError(f"data.fold: must lie in 0..{self.folds - 1}, got {self.fold}")

    @property
    def all_folders(self) -> tuple[str, ...]:
        """``folder`` (when set) and then ``folders``."""
        return ((self.folder,) if self.folder else ()) + tuple(self.folders)

    def cases_of(self, i: int) -> int:
        """The training-case count of folder ``i`` of :attr:`all_folders` (``-1``: all)."""
        return self.folder_cases[i] if i < len(self.folder_cases) else -1

    @property
    def columns_of_training(self) -> int:
        """Fitness-case columns per training image (``train_columns``, else ``columns``)."""
        return self.train_columns or self.columns

    @property
    def scenes_used(self) -> int:
        """Rendered training cases resolved: ``0`` none, ``-1`` all, ``N``."""
        if self.scene_cases is None:
            return 0 if self.all_folders else -1
        return self.scene_cases


@dataclass(frozen=True)
class GPSettings:
    """Table 2's parameters, and the variation rates and limits (Koza's).

    Attributes:
        population: population size (Table 2: 2000).
        generations: generations counting generation 0 (Table 2: 101).
        tournament: tournament size (Table 2: 7).
        min_depth: ramped half-and-half, smallest depth (Table 2: 6).
        max_depth: ramped half-and-half, largest depth (Table 2: 9).
        crossover: share of offspring by subtree crossover (Koza: 0.9).
        reproduction: share copied (Koza: 0.1).
        subtree_mutation: share by subtree mutation (Koza: 0).
        point_mutation: share by point mutation (Koza: 0).
        depth_limit: largest branch depth after variation (Koza: 17).
        max_nodes: largest program size in nodes (not in the paper).
        elitism: best individuals copied unchanged (the paper: none).
        seed_individual: put Figure 1's seed in generation 0 (the paper did).
        seed_horswill: also put Horswill's window detector in generation 0,
            written as a program (:func:`evorob.vision.perception.primitives.horswill_program_text`)
            with its window and threshold tuned on the run's training cases, as
            the ``horswill`` baseline is (not in the paper; default off).
        seed_threshold: the seed's threshold, set by hand as Martin set his
            (:data:`evorob.vision.perception.baselines.SEED_THRESHOLD_BY_HAND`, 32 grey
            levels squared); runs before it was introduced used 1720, tuned.
    """

    population: int = field(default=2000, metadata={"ge": 2})
    generations: int = field(default=101, metadata={"ge": 1})
    tournament: int = field(default=7, metadata={"ge": 1})
    min_depth: int = field(default=6, metadata={"ge": 0})
    max_depth: int = field(default=9, metadata={"ge": 0})
    crossover: float = field(default=0.9, metadata={"ge": 0, "le": 1})
    reproduction: float = field(default=0.1, metadata={"ge": 0, "le": 1})
    subtree_mutation: float = field(default=0.0, metadata={"ge": 0, "le": 1})
    point_mutation: float = field(default=0.0, metadata={"ge": 0, "le": 1})
    depth_limit: int = field(default=17, metadata={"ge": 1})
    max_nodes: int = field(default=2000, metadata={"ge": 1})
    elitism: int = field(default=0, metadata={"ge": 0})
    seed_individual: bool = True
    seed_horswill: bool = False
    seed_threshold: float = field(
        default=BASELINES["seed"].threshold, metadata={"ge": 0, "finite": True}
    )

    def __post_init__(self) -> None:
        if self.population < 2:
            raise ConfigError(f"gp.population: need at least 2, got {self.population}")
        if self.generations < 1:
            raise ConfigError(f"gp.generations: need at least 1, got {self.generations}")
        if not 1 <= self.tournament <= self.population:
            raise ConfigError(f"gp.tournament: must lie in 1..population, got {self.tournament}")
        if not 0 <= self.min_depth <= self.max_depth:
            raise ConfigError("gp.min_depth, gp.max_depth: need 0 <= min_depth <= max_depth")
        if not 0 <= self.elitism < self.population:
            raise ConfigError(f"gp.elitism: must lie in 0..population-1, got {self.elitism}")


@dataclass(frozen=True)
class VisionConfig(Config):
    """Martin's experiment: data, GP, figures.

    Attributes:
        data: fitness cases.
        gp: Table 2.
        overlay_images: images in the overlay figures of a run.
    """

    data: DataConfig = field(default_factory=DataConfig)
    gp: GPSettings = field(default_factory=GPSettings)
    overlay_images: int = field(default=12, metadata={"ge": 0})

    @preset
    def paper(cls) -> VisionConfig:
        """Table 2: population 2000, 101 generations, 450 fitness cases."""
        return cls()

    @preset
    def quick(cls) -> VisionConfig:
        """The paper's 450 fitness cases, a smaller, shorter run (a few minutes)."""
        return cls(gp=GPSettings(population=400, generations=26, max_nodes=1000))

    @preset
    def smoke(cls) -> VisionConfig:
        """Seconds, for tests: tiny rendered images, a handful of programs."""
        scenes = SceneConfig(n_images=4, camera=Camera(width=80, height=60), shadow_size=256)
        return cls(
            data=DataConfig(scenes=scenes),
            gp=GPSettings(population=12, generations=3, tournament=3, max_nodes=300),
            overlay_images=4,
        )
