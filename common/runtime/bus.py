"""The bus: a Zenoh session with typed put / subscribe / serve / request helpers.

Every payload is a registered pydantic model encoded by :mod:`common.contracts.codec`; every
key comes from :mod:`common.contracts.keys`. A queryable's handler runs on a thread of its own
(never on a Zenoh callback thread), and any error it raises becomes an
:class:`~common.contracts.messages.ErrorReply` — a malformed request can never kill a service.

zenoh-python has no asyncio API; services here are thread-based.

Example::

    with Bus(settings.bus, name="store") as bus:
        bus.serve(bus.keys.store("read"), ArtifactQuery, handle_read)
        reply = bus.request(bus.keys.store("read"), query, ArtifactReply)
"""

from __future__ import annotations

import contextlib
import json
import logging
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, TypeVar

import zenoh

from common.contracts import codec
from common.contracts.base import Model
from common.contracts.errors import (
    ConfigError,
    Gta2Error,
    PeerUnavailableError,
    PermissionDeniedError,
    RemoteError,
    SchemaError,
    UnexpectedSchemaError,
)
from common.contracts.keys import Keys
from common.contracts.manifest import KEY_USES, KeyUse, ServiceManifest
from common.contracts.messages import ErrorReply
from common.runtime.acl import access_control, role_manifest
from common.runtime.certs import CertificateDirectory
from common.runtime.lru import LruCache
from common.runtime.settings import REPO_ROOT, BusSettings

log = logging.getLogger(__name__)

M = TypeVar("M", bound=Model)
Handler = Callable[[Any, str], Model]
"""A queryable handler: (decoded request, key expression of the query) → reply model."""


def _json5_list(values: list[str]) -> str:
    return "[" + ", ".join(f'"{v}"' for v in values) + "]"


def _tls(endpoints: list[str]) -> list[str]:
    return ["tls/" + e.removeprefix("tcp/") if e.startswith("tcp/") else e for e in endpoints]


def _secure(config: zenoh.Config, bus: BusSettings, mode: str, identity: str) -> None:
    """Mutual TLS on every link with ``identity``'s certificate; a router also enforces the
    access control generated from the manifests (``tls+acl``)."""
    assert bus.security.certs_dir is not None
    certificates = CertificateDirectory(bus.security.certs_dir)
    own = certificates.identity(identity)
    tls = {
        "root_ca_certificate": str(certificates.authority),
        "connect_certificate": str(own.certificate),
        "connect_private_key": str(own.private_key),
        "enable_mtls": True,
        "verify_name_on_connect": True,
    }
    if mode == "router":
        tls |= {
            "listen_certificate": str(own.certificate),
            "listen_private_key": str(own.private_key),
        }
        if bus.security.mode == "tls+acl":
            config.insert_json5("access_control", json.dumps(access_control(bus.prefix)))
    config.insert_json5("transport/link/tls", json.dumps(tls))


def zenoh_config(
    bus: BusSettings,
    *,
    mode: str | None = None,
    listen: list[str] | None = None,
    identity: str = "operator",
) -> zenoh.Config:
    """Build the Zenoh config: file (if any) first, then the settings' fields on top.

    In the secure modes (``bus.security``) every ``tcp/`` endpoint is a ``tls/`` one, a
    non-router session is a client of its router (every message passes a router that checks
    it), and ``identity`` names the certificate the session presents.
    """
    config = zenoh.Config()
    if bus.zenoh_config is not None:
        path = bus.zenoh_config if bus.zenoh_config.is_absolute() else REPO_ROOT / bus.zenoh_config
        if not path.is_file():
            raise ConfigError(
                f"bus.zenoh_config {path} does not exist",
                hint="fix the path in the settings file or unset it",
            )
        config = zenoh.Config.from_file(str(path))
    chosen_mode = mode or bus.mode
    secure = bus.security.mode != "off"
    if secure and chosen_mode != "router":
        chosen_mode = "client"
    config.insert_json5("mode", f'"{chosen_mode}"')
    config.insert_json5("scouting/multicast/enabled", "true" if bus.multicast_scouting else "false")
    listen_endpoints = (
        listen
        if listen is not None
        else (bus.router_listen if chosen_mode == "router" else bus.listen)
    )
    connect = bus.router_connect if chosen_mode == "router" else bus.connect
    if secure:
        listen_endpoints, connect = _tls(listen_endpoints), _tls(connect)
        _secure(config, bus, chosen_mode, identity)
    if chosen_mode != "client":
        config.insert_json5("listen/endpoints", _json5_list(listen_endpoints))
    if connect:
        config.insert_json5("connect/endpoints", _json5_list(connect))
    if chosen_mode == "client":
        # a client has no link but its router's: wait for one at open (a router under the
        # same supervisor may still be starting) instead of failing at once
        config.insert_json5("connect/timeout_ms", str(int(bus.client_connect_timeout_s * 1000)))
    config.insert_json5("transport/link/tx/lease", str(bus.lease_ms))
    if chosen_mode == "router":
        # read-only admin space: which queryables and subscribers exist (gta2 status --keys,
        # the manifest tests); writes through it stay refused
        config.insert_json5("adminspace/enabled", "true")
        config.insert_json5("adminspace/permissions", '{"read": true, "write": false}')
    return config


_VERBS: dict[KeyUse, str] = {
    "serves": "serve",
    "subscribes": "subscribe to",
    "publishes": "put on",
    "queries": "query",
}


@dataclass
class Served:
    """A declared queryable and the threads that answer it (they end with the session)."""

    key: str
    queryable: Any
    threads: list[threading.Thread] = field(default_factory=list)


class Bus:
    """A context-managed Zenoh session for one process (or one test)."""

    def __init__(
        self,
        settings: BusSettings,
        *,
        name: str = "client",
        mode: str | None = None,
        listen: list[str] | None = None,
        manifest: ServiceManifest | None = None,
        key_values: dict[str, str] | None = None,
    ) -> None:
        self.settings = settings
        self.name = name
        self.keys = Keys(settings.prefix)
        self.identity = settings.security.identity or (
            manifest.service if manifest is not None else "operator"
        )
        self._role = manifest is None and settings.security.mode == "tls+acl"
        if self._role:
            manifest = role_manifest(self.identity)  # what the routers will let it do
        self.manifest = manifest
        self._allowed = (
            {
                use: [
                    zenoh.KeyExpr(self.keys.expand(d.key, **(key_values or {})))
                    for d in manifest.uses(use)
                ]
                for use in KEY_USES
            }
            if manifest is not None
            else None
        )
        self._verdicts: LruCache[tuple[KeyUse, str], bool] = LruCache(256)
        self.max_payload_bytes = settings.max_payload_bytes
        self._mode = mode
        self._listen = listen
        self._session: zenoh.Session | None = None
        self._declared: list[Any] = []
        self._served: list[Served] = []

    # --- lifetime -----------------------------------------------------------------------
    def open(self) -> Bus:
        """Open the session (idempotent)."""
        if self._session is None:
            self._session = zenoh.open(
                zenoh_config(
                    self.settings, mode=self._mode, listen=self._listen, identity=self.identity
                )
            )
            log.debug("bus %s open, zid %s", self.name, self._session.zid())
            self._await_first_link()
        return self

    def _await_first_link(self, timeout_s: float = 3.0) -> None:
        # A peer's links come up after open() returns; a request sent before the first link
        # would find nobody. Wait (bounded) for one link when we are meant to connect somewhere.
        if (self._mode or self.settings.mode) == "router" or not self.settings.connect:
            return
        info = self.session.info
        deadline = time.monotonic() + timeout_s
        while not (info.routers_zid() or info.peers_zid()) and time.monotonic() < deadline:
            time.sleep(0.01)

    def close(self) -> None:
        """Undeclare everything and close the session (a process must close before exit)."""
        if self._session is None:
            return
        # Served queryables are not undeclared here: their threads block in recv(), and closing
        # the session is what ends those (undeclaring under a blocked recv() is refused).
        for entity in reversed(self._declared):
            with contextlib.suppress(zenoh.ZError):
                entity.undeclare()
        self._session.close()
        self._session = None
        for served in self._served:
            for thread in served.threads:
                thread.join(timeout=5.0)
        self._served.clear()
        self._declared.clear()

    def __enter__(self) -> Bus:
        return self.open()

    def __exit__(self, *exc_info: object) -> None:
        self.close()

    def _declares(self, use: KeyUse, key: str) -> bool:
        assert self._allowed is not None
        expr = zenoh.KeyExpr(key)
        return any(allowed.includes(expr) for allowed in self._allowed[use])

    def _check_declared(self, use: KeyUse, key: str) -> None:
        """With a manifest, a key outside what it declares for ``use`` is a ConfigError."""
        if self._allowed is None or self.manifest is None:
            return
        # a lockstep loop asks for the same key every tick: remember recent verdicts
        if self._verdicts.get_or_create((use, key), lambda: self._declares(use, key)):
            return
        declared = ", ".join(d.key for d in self.manifest.uses(use)) or "none"
        if self._role:
            raise PermissionDeniedError(
                f"{self.identity!r} may not {_VERBS[use]} {key!r} on this bus (its access "
                f"control lets {self.identity} {_VERBS[use]}: {declared})",
                hint="use a certificate of a role that may (bus.security.identity), e.g. "
                "operator to submit; the roles are clients/roles/*.toml",
            )
        raise ConfigError(
            f"service {self.manifest.service} {use} {key!r}, which its manifest does not "
            f"declare (declared {use}: {declared})",
            hint=f"add the key under [[{use}]] in services/{self.manifest.service}/manifest.toml",
        )

    @property
    def session(self) -> zenoh.Session:
        """The underlying Zenoh session (open it first)."""
        if self._session is None:
            raise Gta2Error("the bus is not open; use 'with Bus(...) as bus:'")
        return self._session

    # --- publish / subscribe ------------------------------------------------------------
    def put(self, key: str, message: Model) -> None:
        """Publish a model on ``key`` (reliable, blocking congestion control: never dropped)."""
        self._check_declared("publishes", key)
        payload, encoding = codec.encode(message)
        self.session.put(
            key,
            payload,
            encoding=zenoh.Encoding(encoding),
            congestion_control=zenoh.CongestionControl.BLOCK,
        )

    def subscribe(
        self,
        key: str,
        handler: Callable[[Any, str], None],
        expected: type[Model] | tuple[type[Model], ...] | None = None,
    ) -> Any:
        """Call ``handler(message, key)`` for every valid sample on ``key``.

        Runs on a Zenoh thread: keep the handler short (enqueue work). Invalid samples are
        logged and dropped.
        """

        def on_sample(sample: zenoh.Sample) -> None:
            key_text = str(sample.key_expr)
            try:
                message = codec.decode(
                    sample.payload.to_bytes(),
                    str(sample.encoding),
                    expected,
                    self.max_payload_bytes,
                )
            except UnexpectedSchemaError as exc:
                # another message on a key the wildcard also matches (telemetry under run/*/*)
                log.debug("ignored sample on %s: %s", key_text, exc)
                return
            except SchemaError as exc:
                log.warning("dropped sample on %s: %s", key_text, exc)
                return
            try:
                handler(message, key_text)
            except Exception:
                log.exception("subscriber handler for %s failed", key_text)

        self._check_declared("subscribes", key)
        subscriber = self.session.declare_subscriber(key, on_sample)
        self._declared.append(subscriber)
        return subscriber

    # --- queryables ---------------------------------------------------------------------
    def serve(
        self,
        key: str,
        expected: type[Model] | tuple[type[Model], ...],
        handler: Handler,
        *,
        threads: int = 1,
    ) -> Served:
        """Answer queries on ``key`` with ``handler(request, key) -> reply``.

        ``threads`` workers take queries from one queue. Every failure — undecodable payload,
        wrong schema, oversize, a handler exception — is answered with an ErrorReply.
        """
        self._check_declared("serves", key)
        queryable = self.session.declare_queryable(key, zenoh.handlers.FifoChannel(256))
        served = Served(key=key, queryable=queryable)
        for index in range(threads):
            thread = threading.Thread(
                target=self._answer_loop,
                args=(queryable, expected, handler, key),
                name=f"serve:{key}:{index}",
                daemon=True,
            )
            thread.start()
            served.threads.append(thread)
        self._served.append(served)
        return served

    def _answer_loop(self, queryable: Any, expected: Any, handler: Handler, served: str) -> None:
        while True:
            try:
                query = queryable.recv()
            except zenoh.ZError:
                return  # undeclared or session closed
            try:
                self._answer(query, expected, handler, served)
            finally:
                query.drop()

    def _answer(self, query: zenoh.Query, expected: Any, handler: Handler, served: str) -> None:
        key = str(query.key_expr)
        # A reply names one concrete key: the query's, or where the query named many
        # (svc/*/health) the key this queryable serves (what access control checks it by).
        reply_key = served if "*" in key and "*" not in served else key
        try:
            if query.payload is None:
                raise SchemaError(f"query on {key} carried no payload; send an encoded request")
            request = codec.decode(
                query.payload.to_bytes(), str(query.encoding), expected, self.max_payload_bytes
            )
            reply = handler(request, key)
            payload, encoding = codec.encode(reply)
            query.reply(reply_key, payload, encoding=zenoh.Encoding(encoding))
        except Gta2Error as exc:
            log.info("error reply on %s: %s", key, exc)
            self._reply_error(
                query,
                ErrorReply(
                    code=exc.code,
                    message=exc.message,
                    hint=exc.hint,
                    retryable=exc.retryable,
                    retry_after_s=exc.retry_after_s,
                ),
            )
        except Exception as exc:
            log.exception("handler for %s failed", key)
            self._reply_error(
                query,
                ErrorReply(
                    code="internal",
                    message=f"{type(exc).__name__}: {exc}",
                    hint="a bug in the service; see its log",
                    retryable=False,
                ),
            )

    @staticmethod
    def _reply_error(query: zenoh.Query, error: ErrorReply) -> None:
        payload, encoding = codec.encode(error)
        try:
            query.reply_err(payload, encoding=zenoh.Encoding(encoding))
        except zenoh.ZError as exc:  # the querier went away
            log.debug("could not send error reply: %s", exc)

    # --- requests -----------------------------------------------------------------------
    def request(
        self,
        key: str,
        message: Model,
        reply_type: type[M] | tuple[type[Model], ...],
        timeout_s: float | None = None,
    ) -> M:
        """Send a query and return the first reply as ``reply_type``.

        Raises PeerUnavailableError when nobody answers in time, RemoteError for an error
        reply (with the peer's code, message and hint), SchemaError for a bad reply.
        """
        replies = self._get(key, message, timeout_s)
        if not replies:
            raise PeerUnavailableError(
                f"no service answered {key} within "
                f"{timeout_s or self.settings.request_timeout_s:.1f} s",
                hint="is the service running? check 'gta2 status'",
            )
        return self._decode_reply(replies[0], reply_type)

    def request_all(
        self, key: str, message: Model, reply_type: type[M], timeout_s: float | None = None
    ) -> list[M | Gta2Error]:
        """Send a query to every matching queryable; one entry per reply (errors included)."""
        out: list[M | Gta2Error] = []
        for reply in self._get(key, message, timeout_s, every=True):
            try:
                out.append(self._decode_reply(reply, reply_type))
            except Gta2Error as exc:
                out.append(exc)
        return out

    def _get(
        self, key: str, message: Model, timeout_s: float | None, every: bool = False
    ) -> list[zenoh.Reply]:
        self._check_declared("queries", key)
        payload, encoding = codec.encode(message)
        options: dict[str, Any] = {}
        if every:
            options = {
                "target": zenoh.QueryTarget.ALL,
                "consolidation": zenoh.ConsolidationMode.NONE,
            }
        return list(
            self.session.get(
                key,
                payload=payload,
                encoding=zenoh.Encoding(encoding),
                timeout=timeout_s or self.settings.request_timeout_s,
                congestion_control=zenoh.CongestionControl.BLOCK,
                **options,
            )
        )

    def _decode_reply(self, reply: zenoh.Reply, reply_type: Any) -> Any:
        if reply.ok is not None:
            sample = reply.ok
            return codec.decode(
                sample.payload.to_bytes(), str(sample.encoding), reply_type, self.max_payload_bytes
            )
        error = reply.err
        try:
            decoded = codec.decode(error.payload.to_bytes(), str(error.encoding), ErrorReply)
        except SchemaError:
            raise RemoteError(
                "unknown", error.payload.to_bytes().decode("utf-8", "replace")
            ) from None
        raise RemoteError(
            decoded.code,
            decoded.message,
            hint=decoded.hint,
            retryable=decoded.retryable,
            retry_after_s=decoded.retry_after_s,
        )

    # --- liveliness ---------------------------------------------------------------------
    def declare_token(self, key: str) -> Any:
        """Declare a liveliness token (removed when the session closes or the process dies)."""
        token = self.session.liveliness().declare_token(key)
        self._declared.append(token)
        return token

    def alive(self, selector: str, timeout_s: float = 2.0) -> list[str]:
        """Keys of the liveliness tokens currently matching ``selector``."""
        replies = self.session.liveliness().get(selector, timeout=timeout_s)
        return sorted(str(r.ok.key_expr) for r in replies if r.ok is not None)

    def watch_alive(self, selector: str, handler: Callable[[str, bool], None]) -> Any:
        """Call ``handler(key, alive)`` as tokens appear (True) and vanish (False)."""

        def on_sample(sample: zenoh.Sample) -> None:
            handler(str(sample.key_expr), sample.kind == zenoh.SampleKind.PUT)

        subscriber = self.session.liveliness().declare_subscriber(selector, on_sample, history=True)
        self._declared.append(subscriber)
        return subscriber
