"""The one settings model of gta2, loaded from the settings file and the environment.

Precedence (highest first): explicit overrides passed to :func:`load_settings`, environment
variables ``GTA2_<SECTION>__<FIELD>`` (nested with ``__``, e.g.
``GTA2_AGENTS__SKILL_GENERATOR__PROVIDER=anthropic``), the TOML settings file
(``$GTA2_SETTINGS`` or ``deploy/settings.toml``), then the defaults below.

This is the only module that reads ``os.environ``.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any, Literal

from pydantic import BaseModel, Field, ValidationError, model_validator
from pydantic_settings import (
    BaseSettings,
    PydanticBaseSettingsSource,
    SettingsConfigDict,
    TomlConfigSettingsSource,
)

from common.contracts.errors import ConfigError
from common.contracts.robot import RegroundingMode, SafetyEnvelope

REPO_ROOT = Path(__file__).resolve().parents[2]
DEFAULT_SETTINGS_FILE = REPO_ROOT / "deploy" / "settings.toml"
SETTINGS_ENV = "GTA2_SETTINGS"
ENV_PREFIX = "GTA2_"

ProviderName = Literal["heuristic", "anthropic", "openai", "gemini", "replay"]


SecurityMode = Literal["off", "tls", "tls+acl"]
"""``off``: plain TCP, anyone who reaches a router may do anything (a single host's default).
``tls``: every link is mutual TLS, so only holders of the deployment's certificates connect.
``tls+acl``: and the routers let each certificate do only what its manifest declares."""


class SecuritySettings(BaseModel):
    """Who may connect to the bus and what each may do there (:mod:`common.runtime.acl`).

    In the secure modes every ``tcp/`` endpoint becomes ``tls/`` and services connect as
    clients of their router, so that every message passes a router that checks it.
    """

    mode: SecurityMode = "off"
    certs_dir: Path | None = Field(
        default=None, description="certificates made by 'gta2 certs' (default <data_dir>/certs)"
    )
    identity: str | None = Field(
        default=None,
        description="whose certificate this process presents: a service's own name by "
        "default, 'operator' for clients (or 'viewer', which may only read)",
    )


class BusSettings(BaseModel):
    """Zenoh session and payload limits.

    Default: peer mode, listening on an ephemeral loopback port, connecting to the local
    router endpoint, multicast scouting off — nothing leaves the host unless configured.
    """

    prefix: str = "gta2"
    mode: Literal["peer", "client", "router"] = "peer"
    connect: list[str] = Field(default_factory=lambda: ["tcp/127.0.0.1:7447"])
    listen: list[str] = Field(default_factory=lambda: ["tcp/127.0.0.1:0"])
    router_listen: list[str] = Field(default_factory=lambda: ["tcp/127.0.0.1:7447"])
    router_connect: list[str] = Field(
        default_factory=list,
        description="the routers of the other hosts, which this host's router links to",
    )
    multicast_scouting: bool = False
    zenoh_config: Path | None = Field(
        default=None, description="JSON5 Zenoh config applied before the fields above"
    )
    max_payload_bytes: int = Field(default=64 * 1024 * 1024, gt=0)
    request_timeout_s: float = Field(default=10.0, gt=0)
    lease_ms: int = Field(default=3000, gt=0, description="transport lease (hung peer → gone)")
    client_connect_timeout_s: float = Field(
        default=15.0, gt=0, description="how long a client session waits for its router at open"
    )
    security: SecuritySettings = SecuritySettings()


class RoleSettings(BaseModel):
    """Which provider and model an agent role (or the pointing backend) uses."""

    provider: ProviderName = "heuristic"
    model: str = ""
    base_url: str | None = None
    api_key_env: str | None = Field(
        default=None, description="environment variable holding the API key"
    )
    temperature: float = 0.0
    max_tokens: int = 4096
    timeout_s: float = Field(default=60.0, gt=0)
    max_retries: int = Field(default=4, ge=0, description="transport retries with backoff")
    max_reasks: int = Field(default=2, ge=0, description="re-asks after a schema violation")
    backoff_s: float = Field(default=1.0, gt=0, description="first retry delay; doubles")
    backoff_max_s: float = Field(default=30.0, gt=0, description="longest retry delay")
    replay_run: str | None = Field(default=None, description="run whose calls replay serves")


class AgentsSettings(BaseModel):
    """The three language-agent roles, each with its own provider."""

    task_decomposer: RoleSettings = RoleSettings()
    skill_generator: RoleSettings = RoleSettings()
    parameter_setter: RoleSettings = RoleSettings()
    skill_generator_requests: Literal["all", "per_subtask"] = Field(
        default="all",
        description="ask the Skill Generator for every subtask's step at once, or one request "
        "per subtask (the paper's way: each sees the steps already written)",
    )
    max_repairs: int = Field(
        default=2,
        ge=0,
        description="rounds of repair a language model's output gets when a later stage "
        "rejects it (the error goes back to that agent as feedback); then the run fails",
    )
    cache_observations: int = Field(
        default=8, ge=1, description="observations (per run and version) kept in memory"
    )


class GroundingSettings(BaseModel):
    """The Vision Module: keypoint backend and, for VLM pointing, its provider."""

    backend: Literal["geometric", "vlm"] = "geometric"
    pointing: RoleSettings = RoleSettings()
    marks: bool = Field(
        default=True, description="draw numbered segment marks on the image sent for pointing"
    )
    window_px: int = Field(
        default=3, ge=0, le=20, description="half-size of the mask-aware depth median window"
    )
    snap_radius_px: float = Field(
        default=12.0, ge=0, description="a pointed pixel this close to its object's mask snaps"
    )
    cache_observations: int = Field(
        default=8, ge=1, description="observations (per run and version) kept in memory"
    )
    reground_deadband_m: float = Field(
        default=0.01,
        ge=0,
        description="a keypoint re-grounded while a program runs that moved less than this "
        "keeps its value (the noise of one re-observation, not a moved object)",
    )
    reground_deadband_deg: float = Field(
        default=3.0, ge=0, description="the same for an axis (degrees)"
    )


class RobotSettings(BaseModel):
    """Simulated robots: one process per id; lockstep or real-time."""

    ids: list[str] = Field(default_factory=lambda: ["sim0"])
    mode: Literal["lockstep", "realtime"] = "lockstep"
    physics_dt_s: float = Field(default=0.002, gt=0)
    render_width: int = 640
    render_height: int = 480
    table_z_m: float = Field(
        default=0.0,
        description="height of the work table's surface in the robot's base frame (m), "
        "measured when the cell is set up; the camera's pose is levelled to it",
    )


class ExecutorSettings(BaseModel):
    """Task-axis loop and step termination."""

    rate_hz: float = Field(default=50.0, ge=10.0, le=200.0)
    position_tolerance_m: float = 0.005
    angle_tolerance_rad: float = 0.03
    force_tolerance_n: float = 1.5
    telemetry_every: int = Field(default=5, ge=1, description="publish one sample in N ticks")
    robot_timeout_s: float = Field(default=5.0, gt=0)
    # Task-axis control (common.lib.control); gains are P gains: rate = gain · error.
    position_gain_per_s: float = Field(default=4.0, gt=0, description="translational P gain")
    rotation_gain_per_s: float = Field(default=4.0, gt=0, description="rotational P gain")
    translational_stiffness_n_per_m: float = Field(default=1500.0, gt=0)
    rotational_stiffness_nm_per_rad: float = Field(default=80.0, gt=0)
    grip_force_n: float = Field(default=20.0, gt=0, description="squeeze when closing")
    attach_radius_m: float = Field(
        default=0.08, gt=0, description="a grasped object's keypoint lies this close to the TCP"
    )
    tool_attach_radius_m: float = Field(
        default=0.2, gt=0, description="a tool held at the start has a keypoint this close"
    )
    setpoint_lead_m: float = Field(
        default=0.03, gt=0, description="max distance of the impedance set-point from the TCP"
    )
    setpoint_lead_rad: float = Field(
        default=0.2, gt=0, description="max angle of the set-point from the TCP orientation"
    )
    settle_ticks: int = Field(default=3, ge=1, description="ticks an objective stays converged")
    gripper_settle_s: float = Field(
        default=0.3, gt=0, description="minimum wait after a gripper command before it counts"
    )
    safe_stop_s: float = Field(default=0.2, gt=0, description="hold time commanded on a stop")
    regrounding: RegroundingMode = Field(
        default="off",
        description="re-observe and re-ground the rest of the program while it runs: never "
        "(off), or at every subtask boundary (subtask)",
    )
    reground_timeout_s: float = Field(
        default=10.0, gt=0, description="patience for the Vision Module and the compiler"
    )


class VizSettings(BaseModel):
    """Rerun recordings: one ``.rrd`` per run under ``<data_dir>/recordings``."""

    enabled: bool = True
    stream_to: str | None = Field(default=None, description="rerun gRPC URL of a live viewer")
    debounce_s: float = Field(
        default=0.3, gt=0, description="a run's recording is rewritten once it is quiet this long"
    )
    max_delay_s: float = Field(
        default=2.0, gt=0, description="…and at the latest this long after its first change"
    )
    point_cloud_max_points: int = Field(
        default=100_000, gt=0, description="depth pixels back-projected into scene/points"
    )
    robot_description: Path | None = Field(
        default=None,
        description="the arm's URDF or MJCF file, drawn in the 3D view posed from the joint "
        "states (unset: the simulated UR5e's, services/sim_robot/assets/ur5e_gripper.xml)",
    )
    recordings_per_process: int = Field(
        default=25,
        ge=1,
        description="recordings one writer process makes before it is replaced (rerun-sdk "
        "0.41 leaks a blueprint stream per recording; services/viz/writer.py)",
    )


class StoreSettings(BaseModel):
    """The store's database: a SQLite file in the data dir, or a PostgreSQL server that
    several store instances (and hosts) share."""

    backend: Literal["sqlite", "postgres"] = "sqlite"
    postgres_dsn: str = Field(
        default="",
        description="libpq connection string of the PostgreSQL store, e.g. "
        "postgresql://gta2@db-host:5432/gta2 (a password is best left to PGPASSWORD)",
    )
    local_postgres_port: int = Field(
        default=55432,
        description="loopback port of the PostgreSQL server 'gta2 up --store postgres' runs "
        "in <data_dir>/postgres",
    )
    filename: str = "store.sqlite3"
    synchronous: Literal["FULL", "NORMAL"] = Field(
        default="FULL", description="SQLite synchronous mode: FULL survives power loss too"
    )
    announce_content_max_bytes: int = 256 * 1024
    cache_artifacts: int = Field(
        default=16, ge=1, description="recently committed or read versions answered from memory"
    )
    checkpoint_every_s: float = Field(
        default=0.5,
        gt=0,
        description="WAL checkpoints run on a thread of their own this often, not in a commit",
    )
    max_open_runs_per_robot: int = Field(
        default=100,
        ge=1,
        description="unfinished runs a robot may have queued; a submission beyond is refused "
        "with a retry-after ('busy'), never dropped",
    )
    robot_absent_deadline_s: float = Field(
        default=30.0,
        gt=0,
        description="a run whose robot has had no liveliness token this long fails on the "
        "stages the robot produces (observation, evaluation), with the reason stored",
    )


class HostSettings(BaseModel):
    """What this host runs when its services are spread over several hosts."""

    services: list[str] = Field(
        default_factory=list,
        description="the programs 'gta2 up' starts on this host (router, store, agents, …); "
        "empty: all of them",
    )


class Settings(BaseSettings):
    """Everything configurable, one model."""

    model_config = SettingsConfigDict(
        env_prefix=ENV_PREFIX, env_nested_delimiter="__", extra="forbid", validate_default=True
    )

    data_dir: Path = REPO_ROOT / "data"
    log_level: str = "INFO"
    memory_release_every_s: float = Field(
        default=10.0,
        ge=0,
        description="period of a service's hand-back of freed heap pages to the system (0: never)",
    )
    bus: BusSettings = BusSettings()
    host: HostSettings = HostSettings()
    store: StoreSettings = StoreSettings()
    agents: AgentsSettings = AgentsSettings()
    grounding: GroundingSettings = GroundingSettings()
    robot: RobotSettings = RobotSettings()
    executor: ExecutorSettings = ExecutorSettings()
    safety: SafetyEnvelope = SafetyEnvelope()
    viz: VizSettings = VizSettings()

    @classmethod
    def settings_customise_sources(
        cls,
        settings_cls: type[BaseSettings],
        init_settings: PydanticBaseSettingsSource,
        env_settings: PydanticBaseSettingsSource,
        dotenv_settings: PydanticBaseSettingsSource,
        file_secret_settings: PydanticBaseSettingsSource,
    ) -> tuple[PydanticBaseSettingsSource, ...]:
        path = settings_file()
        sources: list[PydanticBaseSettingsSource] = [init_settings, env_settings]
        if path is not None:
            sources.append(TomlConfigSettingsSource(settings_cls, toml_file=path))
        return tuple(sources)

    @model_validator(mode="after")
    def _certificates_in_the_data_dir(self) -> Settings:
        if self.bus.security.certs_dir is None:
            self.bus.security.certs_dir = self.data_dir / "certs"
        return self

    @property
    def store_path(self) -> Path:
        """The SQLite file of the store."""
        return self.data_dir / self.store.filename

    @property
    def recordings_dir(self) -> Path:
        """Where rerun recordings are written."""
        return self.data_dir / "recordings"

    @property
    def logs_dir(self) -> Path:
        """Where the supervisor writes service logs."""
        return self.data_dir / "logs"


def settings_file() -> Path | None:
    """The settings file in use: ``$GTA2_SETTINGS``, else ``deploy/settings.toml`` if present."""
    explicit = os.environ.get(SETTINGS_ENV)
    if explicit:
        path = Path(explicit)
        if not path.is_file():
            raise ConfigError(
                f"{SETTINGS_ENV}={explicit} does not name a file",
                hint="point it at a TOML file like deploy/settings.toml",
            )
        return path
    return DEFAULT_SETTINGS_FILE if DEFAULT_SETTINGS_FILE.is_file() else None


def load_settings(**overrides: Any) -> Settings:
    """Load the settings; a bad file or variable is a ConfigError naming the field."""
    try:
        return Settings(**overrides)
    except ValidationError as exc:
        raise ConfigError(
            f"invalid settings: {exc}", hint="check the settings file and GTA2_* variables"
        ) from exc


def environment_variable(name: str) -> str | None:
    """Read one environment variable (API keys); the only sanctioned access to os.environ."""
    return os.environ.get(name)


def settings_environment(settings: Settings) -> dict[str, str]:
    """The environment that hands exactly ``settings`` to a child service process.

    This process's environment without its own ``GTA2_*`` variables, plus one
    ``GTA2_<FIELD>`` variable per top-level field holding that field as JSON: a child that
    calls :func:`load_settings` gets the same values whatever its settings file says, so a
    client configures a deployment it starts by passing settings, never by editing its own
    environment.
    """
    env = {k: v for k, v in os.environ.items() if not k.startswith(ENV_PREFIX)}
    dumped = settings.model_dump(mode="json")
    for name, value in dumped.items():
        text = value if isinstance(value, str) else json.dumps(value)
        env[f"{ENV_PREFIX}{name.upper()}"] = text
    return env


def under_supervisor() -> bool:
    """True in a process that supervisord started (it sets ``SUPERVISOR_ENABLED`` in every
    program's environment)."""
    return "SUPERVISOR_ENABLED" in os.environ
