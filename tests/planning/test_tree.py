"""The tree's linked lists over arrays hold what lists would: children in the order hung,
partners in the order linked, through rewires and the arrays' growth."""

import numpy as np
import pytest

from uavplan.planning.tree import Tree


def _descendants(children: list[list[int]], node: int) -> set[int]:
    below, stack = {node}, [node]
    while stack:
        for child in children[stack.pop()]:
            below.add(child)
            stack.append(child)
    return below


@pytest.mark.parametrize("seed", range(8))
def test_children_and_partners_match_a_list_model(seed):
    rng = np.random.default_rng(4400 + seed)
    tree = Tree(np.zeros(3), np.zeros(2), capacity=4)  # tiny, so the arrays double often
    children: list[list[int]] = [[]]
    partners: list[list[np.ndarray]] = [[]]
    for _ in range(400):
        roll = rng.random()
        if tree.size > 3 and roll < 0.3:
            node = int(rng.integers(1, tree.size))
            allowed = [n for n in range(tree.size) if n not in _descendants(children, node)]
            parent = int(rng.choice(allowed))
            children[int(tree.parent[node])].remove(node)
            children[parent].append(node)
            tree.rewire(node, parent, float(rng.uniform(0, 9)))
        elif roll < 0.55:
            node = int(rng.integers(tree.size))
            rows = rng.normal(size=(int(rng.integers(0, 4)), 3))
            if rng.random() < 0.5:
                tree.add_partners(node, rows)
                partners[node].extend(rows)
            else:
                nodes = rng.choice(tree.size, size=min(len(rows), tree.size), replace=False)
                row = rng.normal(size=3)
                tree.add_partner_of_each(nodes, row)
                for each in nodes.tolist():
                    partners[each].append(row)
        else:
            parent = int(rng.integers(tree.size))
            index = tree.add(rng.normal(size=3), rng.normal(size=2), parent, 1.0)
            children[parent].append(index)
            children.append([])
            partners.append([])
    assert tree.size > 100 and tree.partner_count > 64
    for node in range(tree.size):
        assert tree.children_of(node) == children[node]
        expected = np.array(partners[node]).reshape(-1, 3)
        assert np.array_equal(tree.partners_of(node), expected)
        onward = np.concatenate([tree.positions[children[node]], expected])
        assert np.array_equal(tree.onward(node), onward)
