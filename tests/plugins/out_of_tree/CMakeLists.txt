# A third-party plugin built out of tree against an installed Augur (used by plugins_out_of_tree).
cmake_minimum_required(VERSION 3.16)
project(third_party_plugin LANGUAGES C)
find_package(Augur 0.1 REQUIRED)
augur_add_behavior_plugin(third_party SOURCES third_party.c)
