"""The ground side's state machines: upload, download and clear, one mission type each.

The protocol is the MAVLink mission protocol (mavlink-devguide, services/mission.md):

* upload: MISSION_COUNT -> the vehicle asks MISSION_REQUEST_INT(seq) (or the legacy
  MISSION_REQUEST) -> we answer MISSION_ITEM_INT(seq), for whatever seq it asks, as often
  as it asks -> MISSION_ACK. Success is only a MISSION_ACK with MAV_MISSION_ACCEPTED after
  every item has been served; any other result ends the upload and is reported by name
  (once the vehicle has stopped carrying on: see :class:`Machine`).
* download: MISSION_REQUEST_LIST -> MISSION_COUNT -> we ask MISSION_REQUEST_INT(0..n-1), one
  at a time and in order (PX4 aborts a download asked out of order) -> we send MISSION_ACK.

A vehicle gives up on a transfer after its own timeout and retry count and then ignores the
messages that belong to it (PX4, MAVSDK's MissionRawServer and ArduPilot alike; see
:mod:`uavplan.emulator.behaviour` for their source lines). Asking on inside a transaction that
no longer exists cannot succeed, so a machine *restarts* the transfer from its first message
when the vehicle has evidently abandoned it, at most ``retries`` times:

* an upload, when the vehicle stops requesting for ``silence`` seconds (no request, new or
  repeated, while items remain: every autopilot re-requests on its own timer, so silence that
  long means it gave up), or answers MAV_MISSION_OPERATION_CANCELLED (ArduPilot's give-up), or
  holds MAV_MISSION_ERROR without carrying on (PX4's "no transfer"): a new MISSION_COUNT;
* a download, when ``2 x attempts`` requests for one item go unanswered (MAVSDK serves one
  item at most 5 times, then drops the transfer), or its time for one item runs out, or the
  vehicle answers MAV_MISSION_ERROR or OPERATION_CANCELLED (PX4 drops a download asked out of
  order): a new MISSION_REQUEST_LIST, from seq 0 (PX4 and MAVSDK serve a new list only in
  order).

A restart sends MISSION_ACK with MAV_MISSION_OPERATION_CANCELLED first: a vehicle that still
holds the old transfer open (PX4's upload or download, MAVSDK's download) ends it, rather
than ignore or refuse the new one until its own timeout. A restart re-sends everything; items confirmed before it are not trusted, the read-back
decides. ``restarts`` in :class:`TransferStats` says how many a transfer needed.
* clear: MISSION_CLEAR_ALL -> MISSION_ACK.

Every message carries a ``mission_type`` (mission, fence, rally); a machine serves one type
and ignores the others.

Every message that expects an answer has a timeout and is resent a bounded number of times.
The defaults are the spec's: 1.5 s (``timeout``, for MISSION_COUNT, MISSION_REQUEST_LIST,
MISSION_CLEAR_ALL and the vehicle's next request or ACK after an item), 0.25 s
(``item_timeout``, waiting for an item we asked for) and 5 retries. A download re-asks for an
item every ``item_timeout`` for as long as ``retries`` resends at ``timeout`` would wait
(36 tries at the defaults): at 20 % loss each way six tries fail for one item in 450, which
made a 20-item read-back fail one time in 20.

While uploading, it is the vehicle that re-requests a lost item. We send an item it did not
ask for only once per item, after the measured resend timeout and well before the vehicle's
own re-request: the last one and the next one (each of PX4, MAVSDK and ArduPilot takes the
item it waits for and drops or refuses the other without ending the transfer). Once every
item was served we resend the last one after ``timeout`` of silence
(the spec's "resend on timeout"; PX4 answers a repeated last item with its ACK again). Before
that we do not: MAVSDK restarts its re-request timer on any item, so resending the last item
faster than its 0.5 s timer would keep it from ever asking for the next.
ArduPilot and MAVSDK do not answer a repeated last item, so a lost final MISSION_ACK cannot be
recovered by resending. With ``resolve_lost_ack`` the upload machine stops at the first
timeout after every item was served and says so (``ack_lost``): the caller reads the mission
back and decides (:mod:`.transfer`).

The machines are transport-agnostic: ``start(now)``, ``on_message(msg, now)`` and
``on_tick(now)`` return the messages to send; :func:`run_machine` drives one over a link.
"""

from __future__ import annotations

import math
import statistics
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from enum import Enum
from typing import Any

from uavplan.errors import LinkError, UavplanError, VehicleRefusedError
from uavplan.mavlink.link import Link
from uavplan.mavlink.options import TransferOptions
from uavplan.mavlink.protocol import (
    MAV_MISSION_ACCEPTED,
    MAV_MISSION_DENIED,
    MAV_MISSION_ERROR,
    MAV_MISSION_INVALID_SEQUENCE,
    MAV_MISSION_OPERATION_CANCELLED,
    MAV_MISSION_TYPE_MISSION,
    MISSION_TYPE_NAMES,
    Peer,
    item_from_message,
    item_message,
    mission_result_text,
)
from uavplan.mission.items import MissionItem

Progress = Callable[[int, int], None]
MIN_RTO_S = 0.02  # the shortest resend timeout, whatever the measured round trips
ROUND_TRIP_WINDOW = 9
# While a refusal is held, a few resends let the vehicle show it carries on (the refusal may
# be stale: PX4 answers a late duplicate of an upload's item with MAV_MISSION_ERROR); more
# would only flood a vehicle that means it.
RESENDS_WHILE_HELD = 3
# The answers that mean the vehicle ended the transaction, not that it refuses its content:
# the transfer is restarted rather than failed.
RESTART_ON = frozenset({MAV_MISSION_ERROR, MAV_MISSION_OPERATION_CANCELLED})


@dataclass(frozen=True)
class TransferStats:
    """What one transfer cost on the link."""

    sent: int
    received: int
    resends: int
    repeated_requests: int
    ignored: int
    elapsed_s: float
    restarts: int = 0  # transfers begun again from their first message (see above)


class Step(Enum):
    SEND_COUNT = "send count"
    SEND_ITEMS = "send items"
    REQUEST_LIST = "request list"
    REQUEST_ITEMS = "request items"
    CLEAR = "clear"
    DONE = "done"
    FAILED = "failed"


@dataclass
class RoundTrips:
    """Measured round trips (seconds) and the resend timeout they give; one object can be
    shared by the machines of one session, so a read-back starts from the upload's.

    The timeout is 3 x the median of the last :data:`ROUND_TRIP_WINDOW` samples, within
    [MIN_RTO_S, the spec's timeout]. A median, not RFC 6298's smoothed mean: a sample can
    include the vehicle's own re-request timer (its request lost, the vehicle asking again
    0.25-1 s later looks like a slow answer), and a mean would carry such outliers.
    """

    samples: list[float] = field(default_factory=list)

    def add(self, sample: float) -> None:
        self.samples.append(sample)
        del self.samples[:-ROUND_TRIP_WINDOW]

    def timeout(self, bound: float) -> float:
        """The resend timeout; ``bound`` until a round trip is measured."""
        if not self.samples:
            return bound
        return min(bound, max(MIN_RTO_S, 3.0 * statistics.median(self.samples)))

    def tail_timeout(self, bound: float) -> float:
        """A resend timeout above every recent round trip (2 x the largest of the window), for
        requests the vehicle counts: MAVSDK serves one item of a download 5 times at most,
        so re-asking before a slow (delayed, or CPU-starved) answer could come spends them."""
        if not self.samples:
            return bound
        return min(bound, max(MIN_RTO_S, 2.0 * max(self.samples)))


@dataclass
class _Counters:
    sent: int = 0
    received: int = 0
    resends: int = 0
    repeated_requests: int = 0
    ignored: int = 0


class Machine:
    """Shared plumbing: a deadline, a try counter, a held refusal, counters, the outcome.

    A MISSION_ACK with an error does not end the operation at once. MISSION_ACK names no
    operation, so an error ACK may be stale (PX4 answers a late duplicate of an upload's
    item with MAV_MISSION_ERROR after the upload ended) or not final (ArduPilot answers an
    unexpected item with MAV_MISSION_INVALID_SEQUENCE and goes on; PX4 answers a repeated
    MISSION_COUNT with MAV_MISSION_ERROR and goes on). The refusal is held for ``timeout``:
    if the vehicle carries on with the operation it is dropped, otherwise it is what the
    operation fails with, by name.
    """

    what = "operation"
    # Refusals that are never final by themselves: the operation ends by its own timeout and
    # reports them only then.
    NOT_FINAL: frozenset[int] = frozenset()

    def __init__(
        self,
        peer: Peer,
        options: TransferOptions,
        dialect: Any,
        mission_type: int = MAV_MISSION_TYPE_MISSION,
        round_trips: RoundTrips | None = None,
    ) -> None:
        self.round_trips = round_trips if round_trips is not None else RoundTrips()
        self.peer = peer
        self.options = options
        self.dialect = dialect
        self.mission_type = mission_type
        self.step = Step.DONE
        self.deadline = math.inf
        self.tries = 0
        self.give_up_at = math.inf
        self.budget = 0.0
        self.sent_at: float | None = None  # first send of what we wait for (Karn: not resends)
        self.error: UavplanError | None = None
        self.counters = _Counters()
        self.started = 0.0
        self.finished = 0.0
        self.refusal: int | None = None
        self.refusal_at = math.inf
        self.refusals_dropped = 0
        self.resends_while_held = 0
        self.restarts = 0
        self.restart_limit = options.retries

    @property
    def done(self) -> bool:
        return self.step in (Step.DONE, Step.FAILED)

    @property
    def wake_at(self) -> float:
        """When on_tick next has something to do."""
        held = self.refusal_at + self.options.timeout if self._final_refusal else math.inf
        return min(self.deadline, held)

    @property
    def _final_refusal(self) -> bool:
        return self.refusal is not None and self.refusal not in self.NOT_FINAL

    def _finish(self, now: float) -> None:
        self.step = Step.DONE
        self.finished = now
        self.deadline = math.inf
        self.refusal = None

    def _fail(self, now: float, error: UavplanError) -> None:
        self.step = Step.FAILED
        self.error = error
        self.finished = now
        self.deadline = math.inf

    def _arm(
        self,
        now: float,
        timeout: float,
        *,
        first: bool,
        budget: float | None = None,
        adaptive: bool = True,
    ) -> None:
        """Wait for an answer at most ``timeout`` before resending (less once round trips
        are measured, with ``adaptive``); give up ``budget`` seconds after the first send
        (default: attempts x timeout, the spec's retries)."""
        if first:
            self.tries = 1
            self.sent_at = now
            self.budget = self.options.attempts * timeout if budget is None else budget
            self.give_up_at = now + self.budget
        else:
            self.tries += 1
            self.sent_at = None
        # Exponential backoff on each resend of the same message (RFC 6298 5.5), never past
        # the spec's timeout: a vehicle that is merely slow is not flooded.
        wait = min(timeout, self._rto(timeout) * 2.0 ** (self.tries - 1)) if adaptive else timeout
        self.deadline = min(now + wait, self.give_up_at)

    def _rto(self, bound: float) -> float:
        """The resend timeout from measured round trips (:class:`RoundTrips`), at most
        ``bound`` (the spec's timeout), which it is until a round trip is measured. On
        loopback a lost item then costs milliseconds rather than the spec's 0.25 s; on a slow
        radio link it stays the spec's. Giving up stays time-based (``give_up_at``), so a
        short timeout never means fewer seconds of patience."""
        return self.round_trips.timeout(bound)

    def _answered(self, now: float) -> None:
        """What we waited for came: one round-trip sample, if it answered a first send."""
        if self.sent_at is None:
            return
        self.round_trips.add(max(0.0, now - self.sent_at))
        self.sent_at = None

    def _hold_refusal(self, code: int, now: float) -> None:
        if self.refusal is None:
            self.refusal_at = now
            self.resends_while_held = 0
        # PX4 answers a late duplicate of a refused item with the generic MAV_MISSION_ERROR:
        # it must not hide the specific reason already held.
        elif code == MAV_MISSION_ERROR and self.refusal != MAV_MISSION_ERROR:
            return
        self.refusal = code

    def _carried_on(self) -> None:
        """The vehicle answered as the operation expects: a held refusal was not final."""
        if self.refusal is not None:
            self.refusal = None
            self.refusals_dropped += 1

    @property
    def label(self) -> str:
        """'upload' for the mission, 'fence upload' for the fence, and so on."""
        if self.mission_type == MAV_MISSION_TYPE_MISSION:
            return self.what
        return f"{MISSION_TYPE_NAMES.get(self.mission_type, self.mission_type)} {self.what}"

    def _refused(self) -> VehicleRefusedError:
        assert self.refusal is not None
        return VehicleRefusedError(
            f"vehicle refused the {self.label}: {mission_result_text(self.refusal)}"
        )

    def on_tick(self, now: float) -> list[Any]:
        if self.done:
            return []
        if self._final_refusal and now >= self.refusal_at + self.options.timeout:
            return self._refusal_final(now)
        if now < self.deadline:
            return []
        if self._final_refusal and self.resends_while_held >= RESENDS_WHILE_HELD:
            return []  # enough asking a vehicle that refused: let the refusal turn final
        if self._final_refusal:
            self.resends_while_held += 1
        if now >= self.give_up_at:
            self._fail(now, self._refused() if self.refusal is not None else self._timed_out())
            return []
        self.counters.resends += 1
        return self._out(*self._resend(now))

    def _refusal_final(self, now: float) -> list[Any]:
        """A held refusal the vehicle did not carry on from: the operation fails with it."""
        self._fail(now, self._refused())
        return []

    def _may_restart(self) -> bool:
        return self.restarts < self.restart_limit

    @property
    def _restarted(self) -> str:
        return f"; {self.restarts} restarts" if self.restarts else ""

    def _resend(self, now: float) -> list[Any]:
        raise NotImplementedError

    def _timed_out(self) -> UavplanError:
        raise NotImplementedError

    def stats(self) -> TransferStats:
        c = self.counters
        return TransferStats(
            sent=c.sent,
            received=c.received,
            resends=c.resends,
            repeated_requests=c.repeated_requests,
            ignored=c.ignored,
            elapsed_s=max(0.0, self.finished - self.started),
            restarts=self.restarts,
        )

    def _ack(self, code: int) -> Any:
        return self.dialect.MAVLink_mission_ack_message(
            self.peer.target_system, self.peer.target_component, code, self.mission_type
        )

    def _out(self, *msgs: Any) -> list[Any]:
        self.counters.sent += len(msgs)
        return list(msgs)

    def _relevant(self, msg: Any, types: frozenset[str]) -> bool:
        if msg.get_type() not in types:
            return False
        if not self.peer.accepts(msg):
            self.counters.ignored += 1
            return False
        if getattr(msg, "mission_type", MAV_MISSION_TYPE_MISSION) != self.mission_type:
            self.counters.ignored += 1  # about another mission type (fence, rally)
            return False
        self.counters.received += 1
        return True

    def start(self, now: float) -> list[Any]:
        raise NotImplementedError

    def on_message(self, msg: Any, now: float) -> list[Any]:
        raise NotImplementedError


class _RestartingMachine(Machine):
    """A transfer that starts again from its first message when the vehicle abandoned it."""

    def _refusal_final(self, now: float) -> list[Any]:
        # A held error or cancel (the vehicle gave up, or is busy with a transfer it dropped):
        # start again rather than fail, while restarts last.
        if self.refusal in RESTART_ON and self._may_restart():
            return self._restart(now)
        return super()._refusal_final(now)

    def _restart(self, now: float) -> list[Any]:
        raise NotImplementedError


class UploadMachine(_RestartingMachine):
    """The ground side of a mission upload (SEND_COUNT -> SEND_ITEMS -> DONE)."""

    TYPES = frozenset({"MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK", "MISSION_COUNT"})
    what = "upload"
    # ArduPilot answers a duplicated or resent item it did not ask for with
    # INVALID_SEQUENCE and goes on: a lost re-request after it must not end the upload.
    NOT_FINAL = frozenset({MAV_MISSION_INVALID_SEQUENCE})

    def __init__(
        self,
        items: Sequence[MissionItem],
        peer: Peer,
        options: TransferOptions,
        dialect: Any,
        on_progress: Progress | None = None,
        *,
        mission_type: int = MAV_MISSION_TYPE_MISSION,
        resolve_lost_ack: bool = False,
        round_trips: RoundTrips | None = None,
        silence: float | None = None,
        restart_limit: int | None = None,
        rerequest: float | None = None,
    ) -> None:
        super().__init__(peer, options, dialect, mission_type, round_trips)
        # The vehicle's own re-request interval: while items remain, the last item and the
        # next are sent once more after the measured resend timeout, if that comes well
        # before the vehicle would ask again (a lost item or a lost request then costs a round
        # trip, not the vehicle's timer). Once only: each item restarts MAVSDK's timer, so
        # repeated resends would hold its request back.
        self.rerequest = rerequest
        self.early_resend_at = math.inf
        # How long no request may come while items remain before the upload is restarted:
        # the vehicle's patience (``silence``, from the firmware policy), never longer than
        # the retries at ``timeout`` would wait.
        budget = options.attempts * options.timeout
        self.silence = budget if silence is None else min(budget, silence)
        if restart_limit is not None:
            self.restart_limit = restart_limit
        self.items = tuple(items)
        self.on_progress = on_progress
        self.resolve_lost_ack = resolve_lost_ack
        self.served: set[int] = set()  # asked for in this round (since the last COUNT)
        self.final_sent = False
        self.last_seq: int | None = None
        self.last_progress = 0.0
        self.early_accepts = 0
        self.ack_lost = False
        self.served_at = 0.0

    @property
    def all_served(self) -> bool:
        """The last item went out in this round (asked for, or sent ahead). Every autopilot
        asks in order, so a vehicle asking for the last item holds the others; whether it
        got them all the final ACK or the read-back says."""
        return self.final_sent or not self.items

    def on_tick(self, now: float) -> list[Any]:
        # Every item served, no ACK for ``timeout`` and no refusal held: with
        # resolve_lost_ack, stop here and let the caller read the mission back rather than
        # resend the last item, which ArduPilot and MAVSDK do not answer.
        if (
            self.resolve_lost_ack
            and not self.done
            and self.step is Step.SEND_ITEMS
            and self.all_served
            and not self._final_refusal
            and now >= self.served_at + self._lost_ack_wait
        ):
            self.ack_lost = True
            self._finish(now)
            return []
        if (
            not self.done
            and self.step is Step.SEND_COUNT
            and self.refusal == MAV_MISSION_ERROR
            and now >= self.give_up_at
            and self._may_restart()
        ):
            return self._restart(now)  # busy all along: cancel whatever it holds open, again
        if (
            not self.done
            and self.step is Step.SEND_ITEMS
            and not self.all_served
            and not self._final_refusal
        ):
            if now >= self.give_up_at:
                return self._restart(now)  # the vehicle stopped requesting: it gave up
            if now >= self.early_resend_at and self.last_seq is not None:
                self.early_resend_at = math.inf
                self.deadline = self.give_up_at
                self.sent_at = None  # what answers it is no round trip to learn from
                # The last item and the next one: whichever the vehicle waits for (our item
                # lost, or its request for the next), it takes; the other it drops (PX4,
                # MAVSDK) or answers INVALID_SEQUENCE and goes on (ArduPilot).
                ahead = [self.last_seq + 1] if self.last_seq + 1 < len(self.items) else []
                self.counters.resends += 1 + len(ahead)
                out = self._out(*(self._item(seq) for seq in (self.last_seq, *ahead)))
                if ahead and ahead[0] == len(self.items) - 1:
                    self.final_sent = True  # now wait for the final ACK
                    self.last_seq = ahead[0]
                    self.served_at = now
                    self._arm(now, self.options.timeout, first=False)
                return out
        return super().on_tick(now)

    @property
    def wake_at(self) -> float:
        wake = super().wake_at
        if self.resolve_lost_ack and self.all_served and self.step is Step.SEND_ITEMS:
            wake = min(wake, self.served_at + self._lost_ack_wait)
        return wake

    @property
    def _lost_ack_wait(self) -> float:
        """How long the final ACK may take before the mission is read back instead: eight
        measured resend timeouts, at most ``timeout`` (a read-back follows anyway)."""
        return min(self.options.timeout, 8.0 * self._rto(self.options.timeout))

    @property
    def _final_refusal(self) -> bool:
        # PX4 answers a MISSION_COUNT with MAV_MISSION_ERROR while it still serves a download
        # whose final ACK it missed, until its own 5 s timeout: the COUNT's resends go on.
        if self.refusal == MAV_MISSION_ERROR and self.step is Step.SEND_COUNT:
            return False
        return super()._final_refusal

    def _restart(self, now: float) -> list[Any]:
        """Begin the upload again with a new MISSION_COUNT (or fail, once restarts ran out)."""
        if not self._may_restart():
            self._fail(now, self._refused() if self.refusal is not None else self._timed_out())
            return []
        self.restarts += 1
        self.refusal = None
        # A vehicle that did not take the restart (MAVSDK ignores a COUNT while its transfer
        # lives; PX4 answers it with an error) asks on for the rest only: that is served as
        # well, the items being the same in every round, and the read-back decides.
        self.served.clear()
        self.final_sent = False
        self.last_seq = None
        self.early_resend_at = math.inf
        self.step = Step.SEND_COUNT
        self._arm(now, self.options.timeout, first=True)
        if self.on_progress is not None:
            self.on_progress(0, len(self.items))
        # OPERATION_CANCELLED first: PX4 ends a transfer it still holds open on it.
        return self._out(self._ack(MAV_MISSION_OPERATION_CANCELLED), self._count())

    def _count(self) -> Any:
        return self.dialect.MAVLink_mission_count_message(
            self.peer.target_system,
            self.peer.target_component,
            len(self.items),
            self.mission_type,
        )

    def _item(self, seq: int) -> Any:
        return item_message(self.dialect, self.peer, seq, self.items[seq], self.mission_type)

    def start(self, now: float) -> list[Any]:
        self.started = self.last_progress = now
        self.step = Step.SEND_COUNT
        self._arm(now, self.options.timeout, first=True)
        if self.on_progress is not None:
            self.on_progress(0, len(self.items))
        return self._out(self._count())

    def _resend(self, now: float) -> list[Any]:
        self._arm(now, self.options.timeout, first=False)
        if self.step is Step.SEND_COUNT:
            return [self._count()]
        assert self.last_seq is not None
        return [self._item(self.last_seq)]  # the item asked for last, asked for again

    def _timed_out(self) -> UavplanError:
        n = len(self.items)
        spacing = f"{self.tries} tries in {self.budget:g} s"
        spacing += self._restarted
        if self.step is Step.SEND_COUNT:
            return LinkError(
                f"{self.label} timed out: no MISSION_REQUEST from the vehicle after MISSION_COUNT "
                f"({spacing})"
            )
        if self.all_served:
            return LinkError(
                f"{self.label} timed out: every item was sent but the vehicle sent no MISSION_ACK "
                f"after the last one ({spacing}); it may or may not hold the new mission "
                f"(uavplan download shows what it holds)"
            )
        return LinkError(
            f"{self.label} timed out: the vehicle stopped requesting items after seq "
            f"{self.last_seq} and no restart helped "
            f"({len(self.served)}/{n} served; {self.silence:g} s of silence{self._restarted})"
        )

    def on_message(self, msg: Any, now: float) -> list[Any]:
        if self.done or not self._relevant(msg, self.TYPES):
            return []
        if msg.get_type() == "MISSION_ACK":
            return self._on_ack(int(msg.type), now)
        if msg.get_type() == "MISSION_COUNT":
            # The vehicle still serves a download whose final ACK it missed (MAVSDK repeats
            # its count, and queues our upload behind it): end that download.
            return self._out(self._ack(MAV_MISSION_OPERATION_CANCELLED))
        seq = int(msg.seq)
        n = len(self.items)
        if seq >= n:
            self.counters.ignored += 1  # a request beyond the count we sent: not ours
            return []
        self._carried_on()
        self.step = Step.SEND_ITEMS
        repeated = seq in self.served
        if repeated:
            self.counters.repeated_requests += 1
            stalled = now - self.last_progress
            if stalled > self.options.attempts * self.options.timeout:
                self._fail(
                    now,
                    LinkError(
                        f"{self.label} stalled: the vehicle kept re-requesting seq {seq} for "
                        f"{stalled:.1f} s without accepting it"
                    ),
                )
                return []
        else:
            self._answered(now)
            self.served.add(seq)
            self.last_progress = now
            if self.on_progress is not None:
                self.on_progress(len(self.served), n)
        self.last_seq = seq
        self.served_at = now
        self.final_sent = self.final_sent or seq == n - 1
        self.early_resend_at = math.inf
        if self.all_served:
            self._arm(now, self.options.timeout, first=True)
        else:
            # Wait for the vehicle's own re-request (but for one early resend, see
            # ``rerequest``), and restart if none comes for ``silence``.
            self._arm(now, self.silence, first=True, budget=self.silence, adaptive=False)
            rto = self._rto(self.options.timeout)
            if self.rerequest is not None and not repeated and rto < self.rerequest / 2:
                self.early_resend_at = now + rto
                self.deadline = min(self.deadline, self.early_resend_at)
        if repeated:
            # A re-request comes on the vehicle's own timer (ArduPilot's is 1 s): what follows
            # it is no round trip to learn from (Karn).
            self.sent_at = None
        return self._out(self._item(seq))

    def _on_ack(self, code: int, now: float) -> list[Any]:
        if code == MAV_MISSION_OPERATION_CANCELLED and self._may_restart():
            return self._restart(now)  # the vehicle gave up on this upload (ArduPilot)
        if code != MAV_MISSION_ACCEPTED:
            self._hold_refusal(code, now)
        elif self.all_served:
            self._finish(now)
        else:
            # Accepted before every item was asked for: a stale ACK from an earlier
            # operation, or a vehicle that lost track. Never a success.
            self.early_accepts += 1
            self.counters.ignored += 1
        return []


class DownloadMachine(_RestartingMachine):
    """The ground side of a mission download (REQUEST_LIST -> REQUEST_ITEMS -> DONE).

    ``serving``: the items of an upload whose final ACK was lost. A vehicle that did not get
    the last item is still receiving: it refuses the list (ArduPilot MAV_MISSION_DENIED) and
    re-requests the item. Such a request is answered, the refusal dropped and the list
    asked for again, so the read-back shows what the vehicle holds once it is done.
    """

    TYPES = frozenset({"MISSION_COUNT", "MISSION_ITEM_INT", "MISSION_ITEM", "MISSION_ACK"})
    REQUESTS = frozenset({"MISSION_REQUEST_INT", "MISSION_REQUEST"})
    what = "download"

    def __init__(
        self,
        peer: Peer,
        options: TransferOptions,
        dialect: Any,
        on_progress: Progress | None = None,
        *,
        mission_type: int = MAV_MISSION_TYPE_MISSION,
        serving: Sequence[MissionItem] = (),
        round_trips: RoundTrips | None = None,
        only_count: int | None = None,
    ) -> None:
        super().__init__(peer, options, dialect, mission_type, round_trips)
        self.on_progress = on_progress
        self.serving = tuple(serving)
        # With ``only_count``: a vehicle that holds another number of items is not read on
        # (the download ends, OPERATION_CANCELLED, ``cut_short``): it cannot hold those items.
        self.only_count = only_count
        self.cut_short = False
        self.count = 0
        self.items: list[MissionItem] = []
        self.legacy_items = 0
        self.served_requests = 0
        # Re-ask for an item for as long as the retries at ``timeout`` would wait (at least
        # ``attempts`` tries): loss costs a resend timeout per try, not a failure after six.
        self.item_budget = max(
            options.attempts * options.timeout, options.attempts * options.item_timeout
        )
        # So many unanswered requests for one item mean the vehicle dropped the download
        # (MAVSDK serves an item 5 times at most, then drops it): ask for the list again.
        self.restart_after = 2 * options.attempts
        # A restart of a download is cheap (the vehicle answers fast), and on a link that
        # reorders PX4 drops downloads often (a late request out of order ends one): twice
        # the restarts of an upload.
        self.restart_limit = 2 * options.attempts

    def _list(self) -> Any:
        return self.dialect.MAVLink_mission_request_list_message(
            self.peer.target_system, self.peer.target_component, self.mission_type
        )

    def _request(self) -> Any:
        return self.dialect.MAVLink_mission_request_int_message(
            self.peer.target_system,
            self.peer.target_component,
            len(self.items),
            self.mission_type,
        )

    def start(self, now: float) -> list[Any]:
        self.started = now
        self.step = Step.REQUEST_LIST
        self._arm(now, self.options.timeout, first=True)
        return self._out(self._list())

    def _rto(self, bound: float) -> float:
        if self.step is Step.REQUEST_ITEMS:
            return self.round_trips.tail_timeout(bound)
        return super()._rto(bound)

    def _resend(self, now: float) -> list[Any]:
        if self.step is Step.REQUEST_LIST:
            self._arm(now, self.options.timeout, first=False)
            return [self._list()]
        if self.tries >= self.restart_after:
            return self._restart(now)
        self._arm(now, self.options.item_timeout, first=False)
        return [self._request()]

    def on_tick(self, now: float) -> list[Any]:
        if (
            not self.done
            and self.step is Step.REQUEST_ITEMS
            and not self._final_refusal
            and now >= self.give_up_at
        ):
            return self._restart(now)
        return super().on_tick(now)

    @property
    def _final_refusal(self) -> bool:
        # Reading back an upload whose final ACK was lost, ArduPilot refuses the list while it
        # still receives (it re-asks for the item it lacks only after 1 s): not final, the
        # list is asked for again until the vehicle is done.
        if self.serving and self.refusal == MAV_MISSION_DENIED and self.step is Step.REQUEST_LIST:
            return False
        return super()._final_refusal

    def _restart(self, now: float) -> list[Any]:
        """Ask for the list again and download from seq 0 (or fail, once restarts ran out)."""
        if not self._may_restart():
            self._fail(now, self._timed_out())
            return []
        self.restarts += 1
        self.refusal = None
        self.items.clear()
        self.count = 0
        self.step = Step.REQUEST_LIST
        self._arm(now, self.options.timeout, first=True)
        # OPERATION_CANCELLED now: MAVSDK and PX4 end a download they still serve on it (and
        # until then MAVSDK ignores a new MISSION_REQUEST_LIST). The list only after the
        # slowest recent round trip, twice: a late request of the old round that reached
        # PX4's new download would be out of order and end it again.
        self.sent_at = None
        self.deadline = now + self.round_trips.tail_timeout(self.options.item_timeout)
        return self._out(self._ack(MAV_MISSION_OPERATION_CANCELLED))

    def _timed_out(self) -> UavplanError:
        if self.step is Step.REQUEST_LIST:
            what = "no MISSION_COUNT after MISSION_REQUEST_LIST"
        else:
            what = f"no MISSION_ITEM_INT for seq {len(self.items)} of {self.count}"
        tries = f"{self.tries} tries in {self.budget:g} s{self._restarted}"
        return LinkError(f"{self.label} timed out: {what} ({tries})")

    def on_message(self, msg: Any, now: float) -> list[Any]:
        if msg.get_type() in self.REQUESTS:
            return self._serve(msg, now)
        if self.done or not self._relevant(msg, self.TYPES):
            return []
        kind = msg.get_type()
        if kind == "MISSION_ACK":
            code = int(msg.type)
            if code == MAV_MISSION_ACCEPTED:
                self.counters.ignored += 1  # stale, from an earlier operation
            elif code in RESTART_ON and self.step is Step.REQUEST_ITEMS and self._may_restart():
                return self._restart(now)  # PX4 dropped the download (a request out of order)
            else:
                self._hold_refusal(code, now)
            return []
        if kind == "MISSION_COUNT":
            if self.step is not Step.REQUEST_LIST:
                self.counters.ignored += 1
                return []
            self._carried_on()
            self._answered(now)
            self.count = int(msg.count)
            if self.on_progress is not None:
                self.on_progress(0, self.count)
            if self.count == 0:
                self._finish(now)
                return self._out(*self._final_ack())
            if self.only_count is not None and self.count != self.only_count:
                self.cut_short = True
                self._finish(now)
                return self._out(self._ack(MAV_MISSION_OPERATION_CANCELLED))
            self.step = Step.REQUEST_ITEMS
            self._arm(now, self.options.item_timeout, first=True, budget=self.item_budget)
            return self._out(self._request())
        # MISSION_ITEM_INT / MISSION_ITEM
        if self.step is not Step.REQUEST_ITEMS:
            self.counters.ignored += 1
            return []
        seq, expected = int(msg.seq), len(self.items)
        if seq != expected:
            self.counters.ignored += 1
            if seq > expected:  # the spec: re-request the expected item
                return self._out(self._request())
            return []  # a duplicate of one we have
        self._carried_on()
        self._answered(now)
        if kind == "MISSION_ITEM":
            self.legacy_items += 1
        self.items.append(item_from_message(msg))
        if self.on_progress is not None:
            self.on_progress(len(self.items), self.count)
        if len(self.items) == self.count:
            self._finish(now)
            return self._out(*self._final_ack())
        self._arm(now, self.options.item_timeout, first=True, budget=self.item_budget)
        return self._out(self._request())

    def _final_ack(self) -> list[Any]:
        """The download's MISSION_ACK, twice: nothing answers it, and a vehicle that misses it
        holds the download open until its own timeout (MAVSDK 2.5 s, PX4 5 s), refusing or
        queueing the next operation meanwhile."""
        return [self._ack(MAV_MISSION_ACCEPTED)] * 2

    def _serve(self, msg: Any, now: float) -> list[Any]:
        """An upload request while we wait for the list: the vehicle is still receiving."""
        if self.done or not self.serving or not self._relevant(msg, self.REQUESTS):
            return []
        seq = int(msg.seq)
        if self.step is not Step.REQUEST_LIST or seq >= len(self.serving):
            self.counters.ignored += 1
            return []
        self.served_requests += 1
        self.counters.repeated_requests += 1
        self._carried_on()  # its refusal of our list was about the upload it is busy with
        self._arm(now, self.options.timeout, first=True)
        return self._out(
            item_message(self.dialect, self.peer, seq, self.serving[seq], self.mission_type)
        )


class ClearMachine(Machine):
    """MISSION_CLEAR_ALL -> MISSION_ACK."""

    TYPES = frozenset({"MISSION_ACK"})
    what = "clear"

    def _clear(self) -> Any:
        return self.dialect.MAVLink_mission_clear_all_message(
            self.peer.target_system, self.peer.target_component, self.mission_type
        )

    def start(self, now: float) -> list[Any]:
        self.started = now
        self.step = Step.CLEAR
        self._arm(now, self.options.timeout, first=True)
        return self._out(self._clear())

    def _resend(self, now: float) -> list[Any]:
        self._arm(now, self.options.timeout, first=False)
        return [self._clear()]

    def _timed_out(self) -> UavplanError:
        return LinkError(
            f"{self.label} timed out: no MISSION_ACK after MISSION_CLEAR_ALL "
            f"({self.tries} tries in {self.budget:g} s)"
        )

    def on_message(self, msg: Any, now: float) -> list[Any]:
        if self.done or not self._relevant(msg, self.TYPES):
            return []
        if int(msg.type) == MAV_MISSION_ACCEPTED:
            self._finish(now)
        else:
            self._hold_refusal(int(msg.type), now)
        return []


def run_machine(link: Link, machine: Machine) -> TransferStats:
    """Drive ``machine`` over ``link`` until it is done; raise its error if it failed."""
    for msg in machine.start(time.monotonic()):
        link.send(msg)
    while not machine.done:
        msg = link.recv(max(0.0, machine.wake_at - time.monotonic()))
        now = time.monotonic()
        out = machine.on_message(msg, now) if msg is not None else []
        out += machine.on_tick(now)
        for reply in out:
            link.send(reply)
    if machine.error is not None:
        raise machine.error
    return machine.stats()
