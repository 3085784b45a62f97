"""What the tests share: small FMI hosts and runners (fmpy, ecos, libcosim, a C host for linux64 and win64), builders
of third-party-style FMUs, the test FMUs' sources (fmus/) and the C host's source (native_host/)."""
