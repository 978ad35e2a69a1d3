#pragma once
/// \file PclQuiet.hpp
/// Internal to rangenav_filters: silences PCL's console once per process (libraries do not print;
/// every PCL result is checked instead). Setting it once, never restoring, keeps it race-free
/// when pipelines run on several threads.
namespace rangenav::filters_detail {
void quietPcl();
}
