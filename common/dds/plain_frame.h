#pragma once
// Frame <-> PlainFrame: the copied and the lent form of one raw frame (idl/mnemo/msg/
// plain_frame.idl). The writer fills a lent sample in place; the reader copies out of its loan
// what it keeps, then returns it.
#include <string>

#include "mnemo/msg/plain_frame.h"
#include "mnemo/msg/sensor.h"

namespace mnemo::dds {

/// `f` into `out`, a lent slot: every field a reader reads is written, since a slot comes back
/// holding an older sample. Only the bytes in use are copied. False, with `why`, when `f` does
/// not fit (its sequences and strings within Frame's IDL bounds always do).
bool FillPlainFrame(const msg::Frame& f, msg::PlainFrame* out, std::string* why);

/// The frame a lent sample holds, into `out` (its buffers reused). `with_color`: the colour is
/// copied too; a reader that never looks at it (the memory's geometric proposer reads depth,
/// mask and boxes) leaves it empty. The sample may be overwritten while this runs (a writer
/// faster than its pool, see dds::LoanReader): every length is bounded by its array before it is
/// used, so a torn sample gives a wrong frame, never a read out of bounds; false, with `why`,
/// when a length is past its array.
bool FrameOfPlain(const msg::PlainFrame& p, bool with_color, msg::Frame* out, std::string* why);

}  // namespace mnemo::dds
