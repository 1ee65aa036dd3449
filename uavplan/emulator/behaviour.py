"""How one autopilot answers the mission protocol where autopilots differ: a policy object the
emulated vehicle (:mod:`.vehicle`) consults instead of branching on the firmware's name.

Each field follows the autopilot's public source; the lines cited are of these commits:

* ArduPilot ``libraries/GCS_MAVLink/MissionItemProtocol.cpp`` at 018d33dc0d91 and
  ``MissionItemProtocol.h`` at 08b63b03a3f4 (functions named, as the read tool gives no line
  numbers for these files);
* PX4 ``src/modules/mavlink/mavlink_mission.cpp`` at 002f10c56c1d (functions named, likewise);
  ``MAVLINK_MISSION_RETRY_TIMEOUT_DEFAULT`` (250 ms) and ``..._PROTOCOL_TIMEOUT_DEFAULT`` (5 s)
  are in ``mavlink_mission.h``;
* MAVSDK ``cpp/src/mavsdk/core/mavlink_mission_transfer_server.cpp`` at 158e33932461 (lines
  cited), the server behind ``MissionRawServer``; it is uavplan's independent test peer, not a
  mode of this emulator.

Giving up on an upload, which is what a ground station must survive:

* ArduPilot, ``MissionItemProtocol::update()``: re-requests the awaited item when
  ``1000 ms + stream slowdown`` passed since its last request; gives up when
  ``upload_timeout_ms`` (8000, the .h) passed since the last *accepted* item
  (``timelast_receive_ms``, set in ``handle_mission_item``), sends MISSION_ACK
  MAV_MISSION_OPERATION_CANCELLED and drops the transfer (``receiving = false``,
  ``link = nullptr``). An item that comes after is ignored (``handle_mission_item`` returns at
  ``link == nullptr``). A MISSION_COUNT from the same ground station while receiving restarts
  the upload (``handle_mission_count``: "we will allow them to restart"); from another,
  MAV_MISSION_DENIED. An item other than the awaited one: MAV_MISSION_INVALID_SEQUENCE, and
  the transfer goes on. Downloads keep no state: any item is served at any time, but not
  while receiving (MAV_MISSION_DENIED).
* PX4, ``MavlinkMissionManager::send()``: re-requests every 250 ms since its last send; gives
  up 5 s after it last *received* anything of the transfer (``_time_last_recv``, refreshed by
  every item, expected or not, in ``handle_mission_item_both`` and by a repeated COUNT), sends
  only STATUSTEXT "Operation timeout" (no MISSION_ACK) and goes idle. Idle, an item whose seq
  is one below the items it got is answered MAV_MISSION_ACCEPTED (taken for the repeated last
  item of a completed upload, "Assume this is a duplicate"), any other MAV_MISSION_ERROR ("No
  transfer"). A repeated MISSION_COUNT is answered by the first request again while nothing
  arrived, by MAV_MISSION_ERROR ("Busy") after, and the transfer goes on
  (``handle_mission_count``). A download is a state too (``handle_mission_request_both``): a
  request for the awaited seq or the one before is served; any other ends the download with
  MAV_MISSION_ERROR ("Req. WP was unexpected"); idle, requests are ignored silently. It ends
  on the ground station's MISSION_ACK (any result, ``handle_mission_ack``) or 5 s after the
  last request; until then a MISSION_COUNT is refused with MAV_MISSION_ERROR ("IGN
  MISSION_COUNT: Busy"), while a MISSION_REQUEST_LIST from the same partner restarts it.
* MAVSDK (for the docs, and the ground station's timings): re-requests every 0.5 s
  (``DEFAULT_TIMEOUT_S``, ``mavsdk_impl.hpp:185``), 5 retries (``..._server.hpp:147``):
  ``process_timeout`` (lines 319-330) gives up after 5 requests of one item without it and
  sends nothing; any item refreshes the timer (line 281), a duplicate or out-of-order one is
  dropped (lines 286-292). A download serves each item 5 times at most, then drops the
  transfer (lines 507-514), sends nothing either. While a transfer lives, a new MISSION_COUNT
  or MISSION_REQUEST_LIST is answered on the wire by nothing at all
  (``mission_raw_server_impl.cpp:180,226``); after it died, its messages are not listened to.
"""

from __future__ import annotations

from dataclasses import dataclass

from uavplan.mavlink.protocol import (
    MAV_MISSION_DENIED,
    MAV_MISSION_ERROR,
    MAV_MISSION_INVALID_SEQUENCE,
    MAV_MISSION_OPERATION_CANCELLED,
)
from uavplan.mission.items import (
    ARDUPILOT,
    MAV_AUTOPILOT_ARDUPILOTMEGA,
    MAV_AUTOPILOT_PX4,
    PX4,
)


@dataclass(frozen=True)
class VehicleBehaviour:
    """One autopilot's answers (see the module docstring for the source of each).

    A ``*_code`` field is the MAV_MISSION_RESULT sent in a MISSION_ACK, or None for no answer.
    Times are in seconds.
    """

    name: str
    autopilot: int  # MAV_AUTOPILOT of its heartbeat
    home_at_seq0: bool  # the mission type's seq 0 is the vehicle's home
    legacy_requests: bool  # asks with MISSION_REQUEST rather than MISSION_REQUEST_INT
    plain_frames: bool  # reports the plain global frames in a download (else the _INT ones)
    rerequest_s: float  # re-asks for the awaited item this often
    give_up_s: float  # drops an upload this long after ...
    give_up_on_any_item: bool  # ... any item (PX4) or only an accepted one (ArduPilot)
    give_up_code: int | None  # what it sends when it drops an upload
    count_restarts: bool  # a repeated MISSION_COUNT from the same partner starts over
    count_busy_code: int | None  # a repeated MISSION_COUNT, once items arrived (PX4)
    count_other_code: int  # a MISSION_COUNT from another partner while receiving
    unexpected_item_code: int | None  # an item other than the awaited one
    other_partner_item_code: int | None  # an item from another partner while receiving
    idle_item_answers: bool  # idle, answers items (PX4: ACCEPTED for the last, else ERROR)
    list_while_receiving_code: int | None
    request_while_receiving_code: int | None
    request_out_of_range_code: int
    clear_while_busy_code: int | None
    sequential_download: bool  # a download is a state (PX4), not any item at any time
    download_give_up_s: float  # a download state ends this long after the last request


ARDUPILOT_BEHAVIOUR = VehicleBehaviour(
    name=ARDUPILOT,
    autopilot=MAV_AUTOPILOT_ARDUPILOTMEGA,
    home_at_seq0=True,
    legacy_requests=True,
    plain_frames=True,
    rerequest_s=1.0,
    give_up_s=8.0,
    give_up_on_any_item=False,
    give_up_code=MAV_MISSION_OPERATION_CANCELLED,
    count_restarts=True,
    count_busy_code=None,
    count_other_code=MAV_MISSION_DENIED,
    unexpected_item_code=MAV_MISSION_INVALID_SEQUENCE,
    other_partner_item_code=MAV_MISSION_DENIED,
    idle_item_answers=False,
    list_while_receiving_code=MAV_MISSION_DENIED,
    request_while_receiving_code=MAV_MISSION_DENIED,
    request_out_of_range_code=MAV_MISSION_INVALID_SEQUENCE,
    clear_while_busy_code=MAV_MISSION_ERROR,
    sequential_download=False,
    download_give_up_s=0.0,
)

PX4_BEHAVIOUR = VehicleBehaviour(
    name=PX4,
    autopilot=MAV_AUTOPILOT_PX4,
    home_at_seq0=False,
    legacy_requests=False,
    plain_frames=False,
    rerequest_s=0.25,
    give_up_s=5.0,
    give_up_on_any_item=True,
    give_up_code=None,
    count_restarts=False,
    count_busy_code=MAV_MISSION_ERROR,
    count_other_code=MAV_MISSION_ERROR,
    unexpected_item_code=None,
    other_partner_item_code=None,
    idle_item_answers=True,
    list_while_receiving_code=None,
    request_while_receiving_code=MAV_MISSION_ERROR,
    request_out_of_range_code=MAV_MISSION_ERROR,
    clear_while_busy_code=None,
    sequential_download=True,
    download_give_up_s=5.0,
)

BEHAVIOURS = {ARDUPILOT: ARDUPILOT_BEHAVIOUR, PX4: PX4_BEHAVIOUR}
