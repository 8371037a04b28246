#pragma once
/// @file auvtrack.hpp
/// Umbrella header of auvtrack: trajectory tracking for an underactuated planar AUV.
#include <auvtrack/adaptive.hpp>
#include <auvtrack/batch.hpp>
#include <auvtrack/controller.hpp>
#include <auvtrack/errors.hpp>
#include <auvtrack/integrator.hpp>
#include <auvtrack/los.hpp>
#include <auvtrack/metrics.hpp>
#include <auvtrack/path.hpp>
#include <auvtrack/reference.hpp>
#include <auvtrack/scenario.hpp>
#include <auvtrack/signals.hpp>
#include <auvtrack/simulator.hpp>
#include <auvtrack/vehicle.hpp>
#include <auvtrack/version.hpp>
