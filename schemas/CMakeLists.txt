# DDS types generated from augur.idl, as one static C library: augur::dds_types.
idlc_generate(TARGET augur_idl FILES augur.idl WARNINGS no-implicit-extensibility)
# idlc_generate yields an INTERFACE library whose INTERFACE_SOURCES are the generated C files.
# Link it PRIVATE so they are compiled here, once, and not again in every consumer; consumers get
# only the generated headers.
add_library(augur_dds_types STATIC)
target_link_libraries(augur_dds_types PRIVATE augur_idl PUBLIC CycloneDDS::ddsc)
target_include_directories(augur_dds_types PUBLIC
  $<TARGET_PROPERTY:augur_idl,INTERFACE_INCLUDE_DIRECTORIES>)
add_library(augur::dds_types ALIAS augur_dds_types)
