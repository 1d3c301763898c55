using System.Diagnostics.Metrics;
using ClumsyCore.Tests.Pilot;
using ClumsyCore.Tests.Reliability;

namespace ClumsyCore.Tests.Scheduling;

/// <summary>
/// Failures around the movement's and the conditions' code rather than in it, in virtual time: a
/// meter listener that throws inside a tick, a condition whose <c>Current</c> throws. Either faults
/// the task with that exception (stopped_reason -1, drives zeroed); neither may end the task as if
/// nothing had happened.
/// </summary>
public sealed class DriveTaskEngineFailureTests
{
    /// <summary>
    /// A meter listener whose callback throws on the task's third tick measurement (inside the tick,
    /// after MoveNext): the task faults with that exception as an engine failure, and the drives are zeroed.
    /// Only measurements of this test's own task throw (tests of other classes run beside it).
    /// </summary>
    [Fact]
    public void AMeterListenerThatThrowsInATick_FaultsTheTask_AndTheDrivesAreZeroed() => HangGuard.Run(MeterListenerScenario, TimeSpan.FromSeconds(30), () => "a meter listener that throws");

    private static void MeterListenerScenario()
    {
        using var vt = new VirtualTime();
        using var pilot = new TestPilot(vt.Clock, name: "metered");
        string name = $"meter-throws-{Guid.NewGuid():N}";
        var failure = new InvalidOperationException("the exporter is down");
        int ticksSeen = 0;
        using var meters = new MeterListener
        {
            InstrumentPublished = (instrument, listener) =>
            {
                if (instrument.Meter.Name == "Clumsy.DriveTask" && instrument.Name == "clumsy.drivetask.ticks")
                {
                    listener.EnableMeasurementEvents(instrument);
                }
            },
        };
        meters.SetMeasurementEventCallback<long>((_, _, tags, _) =>
        {
            foreach (KeyValuePair<string, object?> tag in tags)
            {
                if (tag.Key == "clumsy.drivetask.name" && Equals(tag.Value, name) && Interlocked.Increment(ref ticksSeen) == 3)
                {
                    throw failure;
                }
            }
        });
        meters.Start();
        IEnumerable<bool> Drives()
        {
            while (true)
            {
                pilot.DObject.Set(300, 0.1);
                yield return true;
            }
        }

        DriveTask task = DriveTask.WaitDriveTaskBegin(pilot.Bind(Drives()), vt.Options(name: name));

        Assert.Same(failure, Assert.Throws<InvalidOperationException>(() => task.Wait()));
        Assert.Equal(StopReason.Faulted, task.StopReason);
        Assert.Equal(-1, task.stopped_reason);
        Assert.Equal("the DriveTask engine failed", task.StopDetail);
        Assert.Equal(VirtualTime.Ms(40), vt.Clock.Timestamp); // the third tick
        Assert.True(pilot.AllDrivesZero());
    }

    /// <summary>
    /// A condition whose <c>Current</c> throws (after its MoveNext returned): the task faults with that
    /// exception, stopped_reason -1. The stop detail is the engine's ("polling conditions"), since
    /// <c>Current</c> is read outside the guarded MoveNext; it is pinned here as it is.
    /// </summary>
    [Fact]
    public void AConditionWhoseCurrentThrows_FaultsTheTask_WithStoppedReasonMinusOne() => HangGuard.Run(
        () =>
        {
            using var vt = new VirtualTime();
            var failure = new InvalidDataException("Current is broken");
            DriveTask task = DriveTask.WaitDriveTaskBegin(Ticks(1000), vt.Options(name: "current"));
            task.DoUntil(new CurrentThrows(failure, throwAfter: 2));

            Assert.Same(failure, Assert.Throws<InvalidDataException>(() => task.Wait()));
            Assert.Equal(StopReason.Faulted, task.StopReason);
            Assert.Equal(-1, task.stopped_reason);
            Assert.Equal("the DriveTask engine failed polling conditions", task.StopDetail);
            Assert.Equal(VirtualTime.Ms(40), vt.Clock.Timestamp);
        },
        TimeSpan.FromSeconds(30),
        () => "a condition whose Current throws");

    private static IEnumerable<bool> Ticks(int n)
    {
        for (int i = 0; i < n; i++)
        {
            yield return true;
        }
    }
}
