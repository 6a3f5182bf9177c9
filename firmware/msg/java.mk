# firmware/msg/java.mk -- Java types of the LCM messages, for lcm-spy (`rths spy`).
#   build/gen/java/rths_lcm.jar   lcm-gen -j of firmware/msg/*.lcm, compiled against the
#                                 lcm.jar of the lcm wheel (javac: openjdk-17-jdk-headless)
# Built by `make build` when javac is there (make setup installs it); skipped otherwise.

JAVAC      := $(shell command -v javac 2>/dev/null)
LCM_JAR    := $(LCM_SP)/share/java/lcm.jar
JAVA_GEN   := $(GEN)/java
JAVA_JAR   := $(JAVA_GEN)/rths_lcm.jar

ifneq ($(JAVAC),)
EXTRA_BUILD += $(JAVA_JAR)
endif
.PHONY: java
java: $(JAVA_JAR)

$(JAVA_JAR): $(MSG_LCM)
	@test -f $(LCM_JAR) || { echo "lcm.jar not found in the lcm wheel ($(LCM_JAR))" >&2; exit 1; }
	@rm -rf $(JAVA_GEN) && mkdir -p $(JAVA_GEN)/src $(JAVA_GEN)/classes
	$(LCM_GEN) -j --jpath $(JAVA_GEN)/src $(MSG_LCM)
	javac -nowarn -encoding UTF-8 -cp $(LCM_JAR) -d $(JAVA_GEN)/classes $$(find $(JAVA_GEN)/src -name '*.java')
	jar cf $@ -C $(JAVA_GEN)/classes .
