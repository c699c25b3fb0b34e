"""The HTTP API (FastAPI): :func:`backend.api.app.create_app` builds it from a
:class:`backend.assembly.Studio` and :class:`backend.api.settings.ApiSettings`.

One router per resource under :mod:`backend.api.routes`; request and response schemas
under :mod:`backend.api.schemas`; dependencies as ``Annotated`` aliases in
:mod:`backend.api.deps`; error mapping in :mod:`backend.api.errors`; the access token
in :mod:`backend.api.auth`. Nothing is created at import.
"""
