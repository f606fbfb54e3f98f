// a core header that includes a test helper: the include rules must refuse it
#include "tests/test_util.hpp"
