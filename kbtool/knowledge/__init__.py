"""Knowledge: the file schemas, their checks, and loading a knowledge base and robots.

``validate`` turns every problem into a located diagnostic and never raises for
bad input; ``load_knowledge`` returns a :class:`~kbtool.knowledge.knowledge_base.KnowledgeBase`
or raises.  Below it are only sensors, scene, geometry and io.
"""
