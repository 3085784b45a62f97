"""The repository root's conftest: pytest puts this folder on sys.path, so the tests import their helpers as
`tests.support.*` from any working directory, and loads the plugins that mark tests needing gcc and that give
every test its time limit and stop the processes it leaves running."""

pytest_plugins = ["tests.support.markers", "tests.support.time_limits"]
