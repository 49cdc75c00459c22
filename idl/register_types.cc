#include "register_types.h"

#include <mutex>

#include "mnemo/msg/commonTypeObject.h"
#include "mnemo/msg/feedbackTypeObject.h"
#include "mnemo/msg/healthTypeObject.h"
#include "mnemo/msg/memoryTypeObject.h"
#include "mnemo/msg/planningTypeObject.h"
#include "mnemo/msg/sensorTypeObject.h"
#include "mnemo/msg/trainingTypeObject.h"
#include "mnemo/msg/worldTypeObject.h"

namespace mnemo::msg {

void RegisterAllTypeObjects() {
  static std::once_flag once;
  std::call_once(once, [] {
    registercommonTypes();
    registersensorTypes();
    registerworldTypes();
    registermemoryTypes();
    registerplanningTypes();
    registerfeedbackTypes();
    registertrainingTypes();
    registerhealthTypes();
  });
}

}  // namespace mnemo::msg
