#include "labels.h"

#include <map>

namespace mnemo::detector {

std::optional<std::string> HouseholdType(const std::string& coco_name) {
  // Types of common/world/data/procthor where ProcTHOR has the object; CamelCase of COCO's name
  // for household objects it lacks. Not listed (nullopt): person, the 10 animals, the 8 vehicles,
  // traffic light, fire hydrant, stop sign, parking meter, bench.
  static const std::map<std::string, std::string> kTypes = {
      {"backpack", "Backpack"}, {"umbrella", "Umbrella"}, {"handbag", "Handbag"}, {"tie", "Tie"},
      {"suitcase", "Suitcase"}, {"frisbee", "Frisbee"}, {"skis", "Skis"}, {"snowboard", "Snowboard"},
      {"sports ball", "BasketBall"}, {"kite", "Kite"}, {"baseball bat", "BaseballBat"},
      {"baseball glove", "BaseballGlove"}, {"skateboard", "Skateboard"}, {"surfboard", "Surfboard"},
      {"tennis racket", "TennisRacket"}, {"bottle", "Bottle"}, {"wine glass", "WineGlass"}, {"cup", "Cup"},
      {"fork", "Fork"}, {"knife", "Knife"}, {"spoon", "Spoon"}, {"bowl", "Bowl"}, {"banana", "Banana"},
      {"apple", "Apple"}, {"sandwich", "Sandwich"}, {"orange", "Orange"}, {"broccoli", "Broccoli"},
      {"carrot", "Carrot"}, {"hot dog", "HotDog"}, {"pizza", "Pizza"}, {"donut", "Donut"}, {"cake", "Cake"},
      {"chair", "Chair"}, {"couch", "Sofa"}, {"potted plant", "HousePlant"}, {"bed", "Bed"},
      {"dining table", "DiningTable"}, {"toilet", "Toilet"}, {"tv", "Television"}, {"laptop", "Laptop"},
      {"mouse", "Mouse"}, {"remote", "RemoteControl"}, {"keyboard", "Keyboard"}, {"cell phone", "CellPhone"},
      {"microwave", "Microwave"}, {"oven", "Oven"}, {"toaster", "Toaster"}, {"sink", "Sink"},
      {"refrigerator", "Fridge"}, {"book", "Book"}, {"clock", "Clock"}, {"vase", "Vase"},
      {"scissors", "Scissors"}, {"teddy bear", "TeddyBear"}, {"hair drier", "HairDrier"},
      {"toothbrush", "Toothbrush"},
  };
  auto it = kTypes.find(coco_name);
  if (it == kTypes.end()) return std::nullopt;
  return it->second;
}

}  // namespace mnemo::detector
