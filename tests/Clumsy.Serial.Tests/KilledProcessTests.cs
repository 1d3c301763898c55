using System.Diagnostics;
using Xunit.Abstractions;
using static Clumsy.Serial.Tests.TestSupport;

namespace Clumsy.Serial.Tests;

/// <summary>
/// The case the controller's timeout exists for: the Clumsy process dies (kill -9) while the motor
/// runs. The sample program drives the simulated controller through a pty pair with keep-alives,
/// the test kills it, and the controller must stop the motor within its own timeout.
/// </summary>
[Collection(PtyTests.Name)]
public sealed class KilledProcessTests(ITestOutputHelper output) : IDisposable
{
    private static readonly TimeSpan ControllerTimeout = TimeSpan.FromMilliseconds(100);

    /// <summary>What the stop may lag the timeout by: the timer thread's wake-up on a loaded VM.</summary>
    private static readonly TimeSpan Margin = TimeSpan.FromMilliseconds(200);

    private readonly PtyPair _pty = PtyPair.Start();

    public void Dispose() => _pty.Dispose();

    [Fact]
    public void A_killed_process_stops_the_motor_within_the_controller_timeout()
    {
        using var sim = new SimulatedMotorController(_pty.B, options: new SimulatedMotorControllerOptions { Timeout = ControllerTimeout });
        long keepAlives = 0;
        sim.LineReceived += (_, e) =>
        {
            if (e.Frame is { Kind: MotorFrameKind.KeepAlive })
            {
                Interlocked.Increment(ref keepAlives);
            }
        };

        string dll = Path.Combine(AppContext.BaseDirectory, "SerialVehicle.dll");
        Assert.True(File.Exists(dll), $"{dll} was not built beside the tests");
        var psi = new ProcessStartInfo("dotnet")
        {
            RedirectStandardOutput = true,
            RedirectStandardError = true,
            UseShellExecute = false,
        };
        foreach (string arg in new[] { dll, _pty.A, "300", "60" })
        {
            psi.ArgumentList.Add(arg);
        }

        using var child = Process.Start(psi) ?? throw new InvalidOperationException("the vehicle process did not start");
        var stderr = new System.Text.StringBuilder();
        child.ErrorDataReceived += (_, e) =>
        {
            lock (stderr)
            {
                stderr.AppendLine(e.Data);
            }
        };
        using var driving = new ManualResetEventSlim();
        child.OutputDataReceived += (_, e) =>
        {
            if (e.Data == "driving")
            {
                driving.Set();
            }
        };
        child.BeginOutputReadLine();
        child.BeginErrorReadLine();
        try
        {
            Assert.True(driving.Wait(TimeSpan.FromSeconds(60)), $"the vehicle process did not start driving within 60 s; stderr:\n{stderr}");
            Assert.True(sim.WaitUntil(s => s.Speed == 300, Patience), "the set-point did not arrive");

            // (Before its first set-point the starting process may have been silent for longer than the
            // timeout — the motor was stopped then — so count the timeouts from here.)
            long timeoutsWhileDriving = sim.State.Timeouts;

            // Let it run on keep-alives alone for a while: several timeouts' worth, and the motor holds.
            Assert.True(sim.WaitUntil(_ => Interlocked.Read(ref keepAlives) >= 25, Patience), $"{keepAlives} keep-alives");
            SimulatedMotorState before = sim.State;
            Assert.Equal((300, false, timeoutsWhileDriving), (before.Speed, before.StoppedByTimeout, before.Timeouts));

            long killedAt = Stopwatch.GetTimestamp();
            child.Kill(); // SIGKILL: no finally, no Dispose, no last zero — only the controller's timeout
            Assert.True(child.WaitForExit(10_000));

            Assert.True(sim.WaitForTimeoutStop(Patience), "the motor did not stop by timeout");
            SimulatedMotorState s = sim.State;
            output.WriteLine($"killed after {keepAlives} keep-alives; last frame {Ms(killedAt, s.LastFrameTimestamp):0.000} ms from the kill; "
                + $"stop {Ms(killedAt, s.StoppedTimestamp):0.000} ms after the kill, {s.SilenceBeforeStop.TotalMilliseconds:0.000} ms after the last frame "
                + $"(timeout {ControllerTimeout.TotalMilliseconds} ms, margin {Margin.TotalMilliseconds} ms)");
            Assert.Equal((0, MotorStopCause.Timeout), (s.Speed, s.StopCause));
            Assert.True(s.StoppedTimestamp > killedAt, "the motor stopped before the process was killed: the keep-alives did not hold it");
            Assert.InRange(s.SilenceBeforeStop, ControllerTimeout, ControllerTimeout + Margin);
        }
        finally
        {
            if (!child.HasExited)
            {
                child.Kill();
                child.WaitForExit(10_000);
            }
        }
    }
}
