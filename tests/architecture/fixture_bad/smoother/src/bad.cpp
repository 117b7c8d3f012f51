// A deliberate violation of the dependency rule, to show that the check fails on one.
#include "proprio/filter/proprio_filter.hpp"
