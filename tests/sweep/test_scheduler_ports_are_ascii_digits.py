"""Ports and descriptor numbers are read by the one number reader (ASCII digits): regex `\\d` and int() also
take Arabic-Indic `٨٧٨٦` and full-width `８７８６` as 8786, which a person typing an address does not mean."""
from __future__ import annotations

import pytest

from cosim.platform.output_path import own_stream
from cosim.sweep.cluster import ClusterInputError, check_address


@pytest.mark.parametrize("port", ["٨٧٨٦", "８７８６", "8٧86"])
def test_a_port_in_other_digits_is_refused(port):
    with pytest.raises(ClusterInputError, match="PORT 1-65535"):
        check_address(f"tcp://127.0.0.1:{port}", "--scheduler")


def test_an_ascii_port_is_accepted():
    assert check_address("tcp://127.0.0.1:8786", "--scheduler") == "tcp://127.0.0.1:8786"


def test_only_ascii_descriptor_numbers_name_this_process_streams():
    assert own_stream("/dev/fd/2") == 2 and own_stream("/proc/self/fd/1") == 1
    assert own_stream("/dev/fd/٢") is None and own_stream("/proc/self/fd/１") is None
