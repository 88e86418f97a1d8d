#include "reports/junit.h"

#include <cmath>
#include <cstdio>

namespace cylpose::reports {
namespace {

// Text as XML character data or an attribute value.
std::string Escaped(const std::string& text) {
  std::string out;
  for (const char c : text) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&apos;";
        break;
      default:
        // XML 1.0 allows no control characters but tab, newline and carriage return.
        if (static_cast<unsigned char>(c) >= 0x20 || c == '\t' || c == '\n' || c == '\r') out += c;
    }
  }
  return out;
}

std::string Number(double v) {
  if (std::isnan(v)) return "none";
  char text[32];
  std::snprintf(text, sizeof text, "%.6g", v);
  return text;
}

std::string Property(const std::string& name, const std::string& value) {
  return "      <property name=\"" + Escaped(name) + "\" value=\"" + Escaped(value) + "\"/>\n";
}

}  // namespace

std::string JUnitXml(const std::string& suite, const std::vector<GateResult>& gates) {
  int failures = 0;
  for (const GateResult& g : gates) failures += g.passed ? 0 : 1;
  std::string xml = "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n";
  const std::string counts = "tests=\"" + std::to_string(gates.size()) + "\" failures=\"" +
                             std::to_string(failures) + "\" errors=\"0\"";
  xml += "<testsuites name=\"cylpose\" " + counts + ">\n";
  xml += "  <testsuite name=\"" + Escaped(suite) + "\" " + counts + ">\n";
  for (const GateResult& g : gates) {
    xml += "    <testcase classname=\"" + Escaped(suite + "." + g.gate.method) + "\" name=\"" +
           Escaped(g.gate.name) + "\">\n";
    xml += "     <properties>\n";
    xml += Property("metric", g.gate.metric);
    if (!g.gate.speedup_vs.empty()) xml += Property("speedup_vs", g.gate.speedup_vs);
    xml += Property("value", Number(g.value));
    xml += Property("op", g.gate.op);
    xml += Property("threshold", Number(g.gate.threshold));
    xml += Property("scored", std::to_string(g.scored));
    xml += "     </properties>\n";
    if (!g.passed) {
      const std::string line = GateLine(g);
      xml += "      <failure message=\"" + Escaped(line) + "\" type=\"gate\">" + Escaped(line) +
             "</failure>\n";
    }
    xml += "    </testcase>\n";
  }
  xml += "  </testsuite>\n</testsuites>\n";
  return xml;
}

}  // namespace cylpose::reports
