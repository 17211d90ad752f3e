# DDS types generated from augur.idl, as one static C library: augur::dds_types.
idlc_generate(TARGET augur_idl FILES augur.idl WARNINGS no-implicit-extensibility)
# idlc_generate yields an INTERFACE library of generated sources; compile them once here.
add_library(augur_dds_types STATIC)
target_link_libraries(augur_dds_types PUBLIC augur_idl CycloneDDS::ddsc)
add_library(augur::dds_types ALIAS augur_dds_types)
