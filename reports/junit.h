#pragma once
// Gate results as JUnit XML, the format CI systems display (GitHub Actions through a test
// reporter, GitLab's artifacts:reports:junit, Jenkins' junit step): one testsuite named for the
// evaluation, one testcase per gate (classname the method, name the gate) with its metric, value
// and threshold as properties; a failed gate is a <failure> whose message is its GateLine.

#include <string>
#include <vector>

#include "reports/gates.h"

namespace cylpose::reports {

std::string JUnitXml(const std::string& suite, const std::vector<GateResult>& gates);

}  // namespace cylpose::reports
