"""The repository root's conftest: pytest puts this folder on sys.path, so the tests import their helpers as
`tests.support.*` from any working directory, and loads the plugin that marks tests needing gcc."""

pytest_plugins = ["tests.support.markers"]
