// The page: resources/view.html with the data and three.js in place of its two markers.
#include <string>

#include "clothmpc/common/error.h"
#include "clothmpc/view/view.h"

extern const char kEmbedded_page[];
extern const unsigned long kEmbedded_page_size;
extern const char kEmbedded_three[];
extern const unsigned long kEmbedded_three_size;

namespace clothmpc::view {

namespace {

void ReplaceOnce(std::string& text, const std::string& marker, const std::string& with) {
  const size_t at = text.find(marker);
  if (at == std::string::npos) throw RuntimeError("the embedded page has no " + marker + " marker (a broken build)");
  text.replace(at, marker.size(), with);
}

}  // namespace

std::string RenderPage(const nlohmann::json& data) {
  std::string page(kEmbedded_page, kEmbedded_page_size);
  // Inside <script>, "</" could close the element: JSON allows "\/" for "/", so it stays data.
  std::string text = data.dump();
  for (size_t at = text.find("</"); at != std::string::npos; at = text.find("</", at + 3)) text.replace(at, 2, "<\\/");
  // three.js first: the data marker comes before it in the page and is found first, and the
  // data (any text) is not searched for a marker afterwards.
  ReplaceOnce(page, "/*CLOTHMPC_THREE*/", std::string(kEmbedded_three, kEmbedded_three_size));
  ReplaceOnce(page, "/*CLOTHMPC_DATA*/", text);
  return page;
}

}  // namespace clothmpc::view
