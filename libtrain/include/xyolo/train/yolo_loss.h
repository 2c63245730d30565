// The YOLO v3 layer's loss and gradient exactly as the original Darknet computes them
// (forward_yolo_layer, src/yolo_layer.c), on the layer's output after its logistic activations;
// AlexeyAB's keys (iou_thresh, the normalizers, iou_loss) as his darknet computes them.
#pragma once

#include <vector>

#include "xyolo/infer/layer.h"

namespace xyolo::train {

// A truth box, normalised to the network input: class, centre, size.
struct TruthBox {
  int cls = 0;
  float x = 0, y = 0, w = 0, h = 0;
};

struct YoloStats {
  // Darknet's *l.cost: the sum of squared deltas over the batch. With an IoU loss, AlexeyAB's:
  // iou_normalizer x the mean of 1 - IoU (1 - GIoU for giou) over the learned truths, plus
  // obj_normalizer x the squared deltas of objectness and classes.
  float cost = 0;
  float avg_iou = 0, recall50 = 0, recall75 = 0, avg_obj = 0, avg_noobj = 0, avg_cat = 0;
  int count = 0;  // truths this layer is responsible for
};

// output: the layer's output for `batch` images ([n][anchors * (5 + classes)][h][w], x, y, obj
// and classes already logistic). truths[b]: image b's boxes (Darknet stops at the first x == 0 and
// uses at most 90). Accumulates the true gradient with respect to the layer's *input* into d_input,
// which is -delta: Darknet's deltas (target - output) pass to the layer below unchanged, so x, y,
// objectness and classes act as binary cross-entropy on logits and w, h as squared error, with box
// scale 2 - w * h. Objectness: 0 - o everywhere, 0 where the best IoU with any truth exceeds
// ignore_thresh, 1 - o at the responsible anchor: the one of all anchors whose shape matches the
// truth best, if it is in this layer's mask, in the truth's cell.
YoloStats yolo_loss(const infer::YoloLayer& layer, const float* output, int batch,
                    const std::vector<std::vector<TruthBox>>& truths, int net_width, int net_height,
                    float* d_input);

// Darknet's box_iou on centre/size boxes (no guard for empty boxes, as Darknet).
float darknet_iou(float ax, float ay, float aw, float ah, float bx, float by, float bw, float bh);

// A box by centre and size, normalised to the network input.
struct Box {
  float x = 0, y = 0, w = 0, h = 0;
};

// The direction in which an IoU loss (iou_loss=iou, giou, diou or ciou) moves the predicted box,
// with AlexeyAB's arithmetic (dx_box_iou in src/box.c): the gradient of the IoU term through the
// box's edges, whose w and h parts are twice the true derivative (its "we do not divide by 2");
// GIoU's enclosing-area term; DIoU's and CIoU's centre-distance term over the enclosing diagonal,
// whose x and y parts carry the diagonal's derivative with the opposite sign to the true one
// (AlexeyAB's, kept so that his cfgs train as there); CIoU's aspect term as in the CIoU paper,
// alpha held constant and the factor 1 / (w^2 + h^2) dropped. Where the boxes do not intersect,
// GIoU, DIoU and CIoU keep only their extra terms, and the intersection is the product of the two
// (negative) overlaps, as there. tests/libtrain/test_yolo_loss.cpp checks each part against the
// losses' definitions, differentiated numerically.
Box iou_loss_direction(const Box& predicted, const Box& truth, infer::IouLoss loss);

}  // namespace xyolo::train
