#include "psvf/positive_span_fixture.hpp"
