#pragma once
namespace mnemo::msg {
/// Registers the TypeObjects of every mnemo IDL file with Fast DDS's TypeObjectFactory. Must run
/// before the process's first participant exists: Fast DDS 2.9 crashes
/// (TypeObjectFactory::is_type_identifier_complete, eProsima/Fast-DDS#3296) when a remote
/// endpoint's TypeObject with a sequence of a nested struct (Frame.detections) is discovered
/// before the local process registered that struct. Idempotent and thread-safe.
void RegisterAllTypeObjects();
}  // namespace mnemo::msg
