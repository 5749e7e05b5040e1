// Everything of the header-only core in one include.
#pragma once

#include "kneectl/closed_loop.hpp"
#include "kneectl/controller.hpp"
#include "kneectl/fatigue_estimator.hpp"
#include "kneectl/fatigue_observer.hpp"
#include "kneectl/fatigue_source.hpp"
#include "kneectl/handover.hpp"
#include "kneectl/muscle_dynamics.hpp"
#include "kneectl/parameters.hpp"
#include "kneectl/pdt_scheduler.hpp"
#include "kneectl/pid.hpp"
#include "kneectl/plant.hpp"
#include "kneectl/reference.hpp"
#include "kneectl/rk4.hpp"
#include "kneectl/status.hpp"
