# Builds libpaper_single.a from the generated controller (tvswarm, codegen/sympy backend).
# Link programs with -lpaper_single -lm.
CC = cc
CFLAGS = -std=c99 -O2 -Wall -Wextra -pedantic
AR = ar

all: libpaper_single.a

libpaper_single.a: paper_single.o
	$(AR) rcs $@ paper_single.o

paper_single.o: paper_single.c paper_single.h
	$(CC) $(CFLAGS) -c paper_single.c -o $@

clean:
	rm -f paper_single.o libpaper_single.a

.PHONY: all clean
