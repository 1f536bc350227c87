// The one-slot "latest value" mailbox between pipeline stages: under a fast producer and a
// slow consumer the consumer sees strictly newer items, always ends with the newest one,
// and every item is either taken or counted as dropped.
#include <QApplication>
#include <QtTest>
#include <atomic>
#include <thread>

#include "app/mailbox.h"
#include "app_test_support.h"

using sl::app::LatestMailbox;

class MailboxTest : public QObject {
    Q_OBJECT

  private slots:
    void putReportsWhetherAWakeIsNeeded() {
        LatestMailbox<int> box;
        QVERIFY(box.empty());
        QVERIFY(box.put(1));   // was empty: wake the consumer
        QVERIFY(!box.put(2));  // already full: the pending wake covers it
        QCOMPARE(box.dropped(), 1L);
        QCOMPARE(box.take().value(), 2);
        QVERIFY(!box.take().has_value());
        QVERIFY(box.put(3));
    }

    void concurrentProducerAndSlowConsumer() {
        LatestMailbox<int> box;
        constexpr int kItems = 200000;
        std::atomic<bool> done{false};
        std::atomic<int> wakes{0};
        std::thread producer([&] {
            for (int i = 1; i <= kItems; ++i)
                if (box.put(i)) wakes.fetch_add(1);
            done.store(true);
        });
        int last = 0, taken = 0;
        bool ordered = true;
        while (!done.load() || !box.empty()) {
            if (auto v = box.take()) {
                ordered = ordered && *v > last;
                last = *v;
                ++taken;
            }
            std::this_thread::yield();
        }
        producer.join();
        QVERIFY(ordered);
        QCOMPARE(last, kItems);
        QCOMPARE(long(taken) + box.dropped(), long(kItems));
        // One wake per item that found the slot empty: exactly the items that were taken.
        QCOMPARE(wakes.load(), taken);
    }
};

SLAPP_TEST_MAIN(MailboxTest, "slapp-mailbox")
#include "test_mailbox.moc"
