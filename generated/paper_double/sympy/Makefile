# Builds libpaper_double.a from the generated controller (tvswarm, codegen/sympy backend).
# Link programs with -lpaper_double -lm.
CC = cc
CFLAGS = -std=c99 -O2 -Wall -Wextra -pedantic
AR = ar

all: libpaper_double.a

libpaper_double.a: paper_double.o
	$(AR) rcs $@ paper_double.o

paper_double.o: paper_double.c paper_double.h
	$(CC) $(CFLAGS) -c paper_double.c -o $@

clean:
	rm -f paper_double.o libpaper_double.a

.PHONY: all clean
