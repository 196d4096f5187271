#pragma once
// Every global operator new of the program that links counting_new.cpp is counted: the
// allocation tests link it (each is a program of its own) and compare the count around the
// calls that must not allocate.
namespace coni::test {

long allocationCount();

// Whether the counter sees an allocation at all (a test that cannot fail otherwise).
bool counterSeesAllocations();

}  // namespace coni::test
