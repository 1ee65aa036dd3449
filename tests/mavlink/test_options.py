"""The link's and the transfer's options: defaults, and one line in one dialect when wrong."""

from __future__ import annotations

import pytest

from uavplan.errors import InputError
from uavplan.mavlink.options import ConnectOptions, TransferOptions


@pytest.mark.parametrize(
    ("make", "message"),
    [
        (lambda: ConnectOptions(baud=0), "--baud: must be positive, got 0"),
        (
            lambda: ConnectOptions(heartbeat_timeout=-1),
            "--heartbeat-timeout: must be positive, got -1",
        ),
        (lambda: ConnectOptions(target_system=256), "--target-system: must be 1..255, got 256"),
        (lambda: ConnectOptions(source_system=0), "--source-system: must be 1..255, got 0"),
        (
            lambda: ConnectOptions(firmware="apm"),
            "--firmware: must be one of ardupilot, px4 (or auto), got 'apm'",
        ),
        (
            lambda: TransferOptions(timeout=0),
            "--timeout: must be a positive number of seconds, got 0",
        ),
        (
            lambda: TransferOptions(item_timeout=float("nan")),
            "--item-timeout: must be a positive number of seconds, got nan",
        ),
        (lambda: TransferOptions(retries=-1), "--retries: must be a whole number >= 0, got -1"),
    ],
)
def test_a_wrong_option_is_one_line_naming_it(make, message):
    with pytest.raises(InputError) as caught:
        make()
    assert str(caught.value) == message


def test_defaults_are_the_mission_protocols():
    assert TransferOptions() == TransferOptions(timeout=1.5, item_timeout=0.25, retries=5)
    assert TransferOptions().attempts == 6
    assert ConnectOptions().baud == 57600 and ConnectOptions().source_system == 255
