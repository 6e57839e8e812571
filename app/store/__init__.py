"""The studio's crash-safe SQLite store (see :mod:`app.store.store` for the durability choices).

Example::

    from app.store import Store, resolve_data_dir

    with Store.open(resolve_data_dir(args.data)) as store:
        session = store.sessions.ensure("sample")
        demo_id = store.demonstrations.add(session, demonstration)
        info, demo = store.demonstrations.get(demo_id)
"""

from app.settings import DATA_ENV, DEFAULT_DATA_DIR, resolve_data_dir
from app.store._schema import SCHEMA_VERSION
from app.store.errors import (
    AlreadyExists,
    InvalidRecord,
    NotFound,
    StoreBusy,
    StoreCorrupt,
    StoreError,
    StoreFull,
    StoreReadOnly,
    StoreUnavailable,
)
from app.store.sessions import DEFAULT_TASK, SAMPLE_SESSION
from app.store.store import DB_NAME, Recovery, Store

__all__ = [
    "DATA_ENV",
    "DB_NAME",
    "DEFAULT_DATA_DIR",
    "DEFAULT_TASK",
    "SAMPLE_SESSION",
    "SCHEMA_VERSION",
    "AlreadyExists",
    "InvalidRecord",
    "NotFound",
    "Recovery",
    "Store",
    "StoreBusy",
    "StoreCorrupt",
    "StoreError",
    "StoreFull",
    "StoreReadOnly",
    "StoreUnavailable",
    "resolve_data_dir",
]
